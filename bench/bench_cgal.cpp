// bench_cgal: opd's PowerDiagram against CGAL's regular triangulation plus its
// dual cells, on exactly the same points in the same run, one thread. Built
// only when CMake finds CGAL (find_package(CGAL QUIET)); no library links it.
//
// Input: bench_cells' family, N uniform random sites in [0,1]^d, radii
// r ~ U[0.25h, 0.5h], weights r^2 (and unweighted). CGAL's side: the regular
// triangulation of the sites and 2^d far corner sites (so that every real
// cell is bounded), then for every real vertex its dual cell: 2D the polygon
// of its faces' weighted circumcentres, 3D the polygons around its edges;
// cells that leave the box are clipped to it (Sutherland–Hodgman), and each
// cell's measure is summed (a check: both sums must be 1). opd's side:
// PowerDiagram::compute on the unit box (cells, facets, measures, centroids).
// Prints cells/s for both (median of R runs, a fresh structure each run,
// process CPU time: the host is shared, and the wall clock would also count
// the time other processes hold the core) and opd/CGAL.
//
// usage: bench_cgal [--runs R] [--max-n N] [--min-n N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Regular_triangulation_3.h>

#include "bench_common.h"
#include "opd/power_diagram.h"

using namespace opd;
using namespace opd::bench;

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using RT2 = CGAL::Regular_triangulation_2<K>;
using RT3 = CGAL::Regular_triangulation_3<K>;
using P2 = K::Point_2;
using P3 = K::Point_3;

// Keeps the part of polygon `in` with coordinate[axis] * sign <= bound.
void clip_polygon(std::vector<Eigen::Vector2d>& in, std::vector<Eigen::Vector2d>& out, int axis, double sign,
                  double bound) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& a = in[k];
    const Eigen::Vector2d& b = in[(k + 1) % n];
    const double sa = sign * a[axis] - bound, sb = sign * b[axis] - bound;
    if (sa <= 0) out.push_back(a);
    if ((sa < 0 && sb > 0) || (sa > 0 && sb < 0)) out.push_back(a + (sa / (sa - sb)) * (b - a));
  }
  in.swap(out);
}

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double twice = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Eigen::Vector2d& a = p[k];
    const Eigen::Vector2d& b = p[(k + 1) % p.size()];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

// Returns {cells/s, sum of measures, non-empty cells}.
std::vector<double> measure_cgal_2d(const SiteSet& s, int runs) {
  const long n = s.positions.cols();
  std::vector<RT2::Weighted_point> points;
  for (long i = 0; i < n; ++i)
    points.emplace_back(P2(s.positions(0, i), s.positions(1, i)), s.weights[i]);
  for (double x : {-3.0, 4.0})
    for (double y : {-3.0, 4.0}) points.emplace_back(P2(x, y), 0.0);
  std::vector<double> rates;
  double total = 0, cells = 0;
  std::vector<Eigen::Vector2d> polygon, scratch;
  for (int r = 0; r < runs; ++r) {
    const double start = cpu_now();
    RT2 rt;
    rt.insert(points.begin(), points.end());
    total = 0;
    cells = 0;
    for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
      const P2& p = v->point().point();
      if (p.x() < -1 || p.x() > 2) continue;  // a far corner site
      polygon.clear();
      auto f = rt.incident_faces(v), done = f;
      bool inside = true;
      do {
        const P2 c = rt.weighted_circumcenter(f);
        polygon.emplace_back(c.x(), c.y());
        inside = inside && c.x() >= 0 && c.x() <= 1 && c.y() >= 0 && c.y() <= 1;
      } while (++f != done);
      if (!inside) {
        clip_polygon(polygon, scratch, 0, -1, 0);
        clip_polygon(polygon, scratch, 0, 1, 1);
        clip_polygon(polygon, scratch, 1, -1, 0);
        clip_polygon(polygon, scratch, 1, 1, 1);
      }
      if (polygon.size() < 3) continue;
      total += polygon_area(polygon);
      ++cells;
    }
    rates.push_back(n / (cpu_now() - start));
  }
  return {median(rates), total, cells};
}

// A convex polyhedron as outward-oriented face polygons, clipped by a plane
// (keeps normal . x <= offset): each face clipped on its own, the cap made of
// the cut points sorted by angle around the plane normal (they are the
// vertices of a convex polygon).
struct Polyhedron {
  std::vector<std::vector<Eigen::Vector3d>> faces;
};

void clip_polyhedron(Polyhedron& p, const Eigen::Vector3d& normal, double offset) {
  std::vector<Eigen::Vector3d> cut;
  std::vector<std::vector<Eigen::Vector3d>> kept;
  for (const auto& face : p.faces) {
    std::vector<Eigen::Vector3d> out;
    const std::size_t n = face.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& a = face[k];
      const Eigen::Vector3d& b = face[(k + 1) % n];
      const double sa = normal.dot(a) - offset, sb = normal.dot(b) - offset;
      if (sa <= 0) out.push_back(a);
      if ((sa < 0 && sb > 0) || (sa > 0 && sb < 0)) {
        out.push_back(a + (sa / (sa - sb)) * (b - a));
        cut.push_back(out.back());
      }
    }
    if (out.size() >= 3) kept.push_back(std::move(out));
  }
  if (cut.size() >= 3) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& c : cut) centre += c;
    centre /= double(cut.size());
    const Eigen::Vector3d e1 = (cut[0] - centre).normalized(), e2 = normal.cross(e1);
    std::sort(cut.begin(), cut.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2((a - centre).dot(e2), (a - centre).dot(e1)) <
             std::atan2((b - centre).dot(e2), (b - centre).dot(e1));
    });
    kept.push_back(cut);
  }
  p.faces.swap(kept);
}

double polyhedron_volume(const Polyhedron& p) {
  if (p.faces.empty()) return 0;
  const Eigen::Vector3d apex = p.faces[0][0];
  double six = 0;
  for (const auto& f : p.faces)
    for (std::size_t k = 1; k + 1 < f.size(); ++k)
      six += (f[0] - apex).dot((f[k] - apex).cross(f[k + 1] - apex));
  return six / 6;
}

std::vector<double> measure_cgal_3d(const SiteSet& s, int runs) {
  const long n = s.positions.cols();
  std::vector<RT3::Weighted_point> points;
  for (long i = 0; i < n; ++i)
    points.emplace_back(P3(s.positions(0, i), s.positions(1, i), s.positions(2, i)), s.weights[i]);
  for (double x : {-3.0, 4.0})
    for (double y : {-3.0, 4.0})
      for (double z : {-3.0, 4.0}) points.emplace_back(P3(x, y, z), 0.0);
  std::vector<double> rates;
  double total = 0, cells = 0;
  std::vector<RT3::Edge> edges;
  Polyhedron cell;
  for (int r = 0; r < runs; ++r) {
    const double start = cpu_now();
    RT3 rt;
    rt.insert(points.begin(), points.end());
    total = 0;
    cells = 0;
    for (auto it = rt.finite_vertices_begin(); it != rt.finite_vertices_end(); ++it) {
      const RT3::Vertex_handle v = it;
      const P3& p = v->point().point();
      if (p.x() < -1 || p.x() > 2) continue;  // a far corner site
      edges.clear();
      rt.finite_incident_edges(v, std::back_inserter(edges));
      cell.faces.resize(edges.size());
      bool inside = true;
      const Eigen::Vector3d x(p.x(), p.y(), p.z());
      for (std::size_t e = 0; e < edges.size(); ++e) {
        std::vector<Eigen::Vector3d>& face = cell.faces[e];
        face.clear();
        auto c = rt.incident_cells(edges[e]), done = c;
        do {
          const P3 q = rt.dual(c);
          face.emplace_back(q.x(), q.y(), q.z());
          inside = inside && q.x() >= 0 && q.x() <= 1 && q.y() >= 0 && q.y() <= 1 && q.z() >= 0 && q.z() <= 1;
        } while (++c != done);
        // Outward: the face's area vector points from v to the edge's other end.
        const RT3::Vertex_handle other =
            edges[e].first->vertex(edges[e].second) == v ? edges[e].first->vertex(edges[e].third)
                                                         : edges[e].first->vertex(edges[e].second);
        const P3& o = other->point().point();
        Eigen::Vector3d area = Eigen::Vector3d::Zero();
        for (std::size_t k = 1; k + 1 < face.size(); ++k) area += (face[k] - face[0]).cross(face[k + 1] - face[0]);
        if (area.dot(Eigen::Vector3d(o.x(), o.y(), o.z()) - x) < 0) std::reverse(face.begin(), face.end());
      }
      if (!inside)
        for (int axis = 0; axis < 3; ++axis) {
          Eigen::Vector3d normal = Eigen::Vector3d::Zero();
          normal[axis] = -1;
          clip_polyhedron(cell, normal, 0);
          normal[axis] = 1;
          clip_polyhedron(cell, normal, 1);
        }
      const double volume = polyhedron_volume(cell);
      if (volume <= 0) continue;
      total += volume;
      ++cells;
    }
    rates.push_back(n / (cpu_now() - start));
  }
  return {median(rates), total, cells};
}

template <int D>
std::vector<double> measure_opd(const SiteSet& s, int runs) {
  const long n = s.positions.cols();
  const Points<D> sites = s.positions;
  const Domain<D> domain = Domain<D>::box(Vec<D>::Zero(), Vec<D>::Ones());
  std::vector<double> rates;
  PowerDiagram<D> diagram;
  for (int r = 0; r < runs; ++r) {
    diagram = PowerDiagram<D>();  // fresh: no hints from the previous run
    const double start = cpu_now();
    diagram.compute(sites, s.weights, domain, DiagramOptions{1});
    rates.push_back(n / (cpu_now() - start));
  }
  return {median(rates), diagram.total_measure(), double(n - diagram.n_empty())};
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 3;
  long max_n = 100000, min_n = 100000;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--runs") && k + 1 < argc) runs = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--max-n") && k + 1 < argc) max_n = std::atol(argv[++k]);
    else if (!std::strcmp(argv[k], "--min-n") && k + 1 < argc) min_n = std::atol(argv[++k]);
    else {
      std::fprintf(stderr, "usage: bench_cgal [--runs R] [--max-n N] [--min-n N]\n");
      return 2;
    }
  }
  std::printf("| d | N | weights | opd cells/s | CGAL cells/s | opd/CGAL | opd sum | CGAL sum | opd cells | CGAL cells |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int dim : {2, 3})
    for (long n = min_n; n <= max_n; n *= 10)
      for (bool weighted : {true, false}) {
        const SiteSet s = random_sites(dim, n, 0, 1, weighted, 12345);
        const ChildResult o = run_in_child([&] { return dim == 2 ? measure_opd<2>(s, runs) : measure_opd<3>(s, runs); });
        const ChildResult c = run_in_child([&] { return dim == 2 ? measure_cgal_2d(s, runs) : measure_cgal_3d(s, runs); });
        if (!o.ok || !c.ok || o.values.size() != 3 || c.values.size() != 3) {
          std::printf("| %d | %ld | %s | failed | | | | | | |\n", dim, n, weighted ? "r^2" : "0");
          continue;
        }
        std::printf("| %d | %ld | %s | %.3g | %.3g | %.2f | %.12g | %.12g | %.0f | %.0f |\n", dim, n, weighted ? "r^2" : "0",
                    o.values[0], c.values[0], o.values[0] / c.values[0], o.values[1], c.values[1], o.values[2], c.values[2]);
        std::fflush(stdout);
      }
  return 0;
}
