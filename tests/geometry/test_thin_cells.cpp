// Cells far longer than wide, against closed-form measures (power_diagram.h,
// accuracy). 2D: a vertex counts as on a clip line when it is within rounding
// of it, and rounding scales with the cell's extent along the line's normal,
// not with its radius. A tolerance relative to the radius (1e-14 R) moved the
// long edges of a cell 5e5 times longer than wide by 2.5e-9 of its width: the
// fuzzer's triangle (0, 0), (4e14, 2), (1, 8e8) lost 1.4e-9 of its area
// between its three cells. 3D keeps the tolerance relative to the radius
// (vertices are rounded at that scale): within the bound the header states.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "opd/domain.h"
#include "opd/power_cell_2d.h"
#include "opd/power_diagram.h"

using namespace opd;

namespace {

// Twice the signed area of a polygon, in long double (the reference).
long double shoelace2(const std::vector<Vec2>& p) {
  long double s = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2& a = p[k];
    const Vec2& b = p[(k + 1) % p.size()];
    s += (long double)a.x() * b.y() - (long double)b.x() * a.y();
  }
  return s;
}

// `n` sites spread over the domain's bounding box.
template <int D>
Points<D> box_sites(const Domain<D>& domain, int n, std::mt19937_64& rng) {
  const Box<D>& box = domain.bounding_box();
  std::uniform_real_distribution<double> u(0.05, 0.95);
  Points<D> sites(D, n);
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < D; ++a) sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * u(rng);
  return sites;
}

// Sum of the cells' areas of `n` sites spread over the triangle's bounding box.
double diagram_area(const Domain2& domain, int n, std::mt19937_64& rng) {
  PowerDiagram2 diagram;
  diagram.compute(box_sites(domain, n, rng), Eigen::VectorXd(), domain, DiagramOptions{1});
  return diagram.total_measure();
}

}  // namespace

TEST_CASE("a clip keeps a vertex 2.5e-9 of the width off a nearly parallel line") {
  // The rectangle [0, 4e14] x [0, 8e8] and the line through (4e14, 2) and
  // (0, 8e8 + 2): its lower right corner (4e14, 0) is 2 below the line, and
  // 2 is below 1e-14 of the rectangle's radius (4e14), far above the
  // rounding of the line's sides (1e-16 of 8e8).
  const double X = 4e14, Y = 8e8;
  const Vec2 a(X, 2), b(0, Y + 2);
  const Vec2 normal = Vec2(b.y() - a.y(), a.x() - b.x()).normalized();  // outward: away from the origin
  PowerCell2 cell;
  cell.reset(Vec2(0, 0), Vec2(X, Y));
  REQUIRE(cell.clip(normal, normal.dot(a), 7));
  // The rectangle below the line: a pentagon.
  std::vector<Vec2> p;
  for (int k = 0; k < cell.size(); ++k) p.push_back(cell.vertex(k));
  REQUIRE(p.size() == 5);  // (0, 0), (X, 0), (X, 2), the line's exit at y = Y, (0, Y)
  // Closed form: the part of the rectangle below the line is the trapezoid
  // with heights 2 (at x = X) and Y + 2 (at x = 0), minus nothing above y = Y
  // but the triangle between y = Y and the line, of legs X * 2 / Y and 2.
  const long double exact =
      0.5L * X * (2.0L + (Y + 2.0L)) - 0.5L * (2.0L * (long double)X / Y) * 2.0L;
  CHECK(std::abs(0.5L * shoelace2(p) - exact) <= 1e-14L * exact);
}

TEST_CASE("thin triangles: the cells' areas sum to the triangle's, to the rounding of its coordinates") {
  // Rounding moves a vertex by ~1e-16 of the coordinates' magnitude L, so a
  // triangle of width L / aspect loses ~1e-16 aspect of its area to it when
  // it is turned (an axis-aligned one keeps its thin coordinate to 1e-16 of
  // the width). The cells' tolerance adds nothing beyond that.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  int cases = 0;
  for (double aspect : {1e2, 1e4, 1e5, 1e6}) {
    double worst_turned = 0, worst_aligned = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const double L = std::pow(10.0, -3 + 18 * u(rng));
      std::vector<Vec2> tri;
      const bool aligned = trial % 2 == 0;
      if (aligned) {  // the fuzzer's shape: (0, 0), (L, ~0), (~0, L / aspect)
        tri = {Vec2::Zero(), Vec2(L, 2e-15 * L * u(rng)), Vec2(2.5e-15 * L * u(rng), L / aspect)};
      } else {  // length L, width L / aspect, turned by a random angle
        const double angle = 2 * 3.14159265358979 * u(rng);
        const Vec2 along(std::cos(angle), std::sin(angle)), across(-along.y(), along.x());
        tri = {Vec2::Zero(), L * along + (L / aspect) * u(rng) * across, 0.3 * L * along + (L / aspect) * across};
      }
      const long double area = 0.5L * std::abs(shoelace2(tri));
      const Domain2 domain = convex_polygon_domain(tri);
      for (int n : {3, 10, 40}) {
        const double error = double(std::abs(diagram_area(domain, n, rng) - area) / area);
        (aligned ? worst_aligned : worst_turned) = std::max(aligned ? worst_aligned : worst_turned, error);
        CHECK_MESSAGE(error <= (aligned ? 1e-13 : 2e-15 * aspect), "aspect " << aspect << " L " << L << " n " << n);
        ++cases;
      }
    }
    MESSAGE("aspect " << aspect << ": worst relative error aligned " << worst_aligned << ", turned " << worst_turned);
  }
  CHECK(cases == 240);
}

TEST_CASE("the fuzzer's triangle: its three cells' areas sum to 1.6e23") {
  // As a convex polygon (Domain2::convex: it used to call these half-planes
  // unbounded, the tip lying 1e6 times their distances from their
  // least-squares point away) and as a mesh of one polygon (polygon_file_domain's
  // fallback, what the fuzzer went through).
  const std::vector<Vec2> corners = {Vec2(0, 0), Vec2(4e14, 2), Vec2(1, 8e8)};
  const double area = 0.5 * (4e14 * 8e8 - 2.0 * 1);  // exact in double
  // (The domain's own measure: the convex path clips it out, to rounding at
  // 1e-16 of its aspect ratio; the mesh path sums its triangles.)
  for (const Domain2& domain : {convex_polygon_domain(corners), convex_polygons_domain(corners, {{0, 1, 2}}, "triangle")}) {
    CHECK_MESSAGE(std::abs(domain.measure() - area) <= 1e-11 * area, "measure " << domain.measure() << " relative " << (domain.measure() - area) / area);
    Points<2> sites(2, 3);  // where the fuzz harness puts them: 0.2, 0.5, 0.8 of the box
    sites << 0.2 * 4e14, 0.5 * 4e14, 0.8 * 4e14, 0.5 * 8e8, 0.8 * 8e8, 0.2 * 8e8;
    PowerDiagram2 diagram;
    diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1});
    CHECK(std::abs(diagram.total_measure() - area) <= 1e-13 * area);
  }
}

TEST_CASE("thin tetrahedra: the cells' volumes sum to the tetrahedron's within 1e-14 R times their facets' area") {
  // The fuzzer's family: a needle 1e5-1e6 times longer than thick with a
  // vertex a few units off an axis plane; and the same turned about a random
  // axis (its faces' planes computed from a needle's far tip, and its volume
  // as triple products of its long edges, came out 1e-16 aspect^2 off: 6e-6).
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0;                       // error over the bound
  double worst_relative[2] = {0, 0};      // aligned, turned
  int cases = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double L = std::pow(10.0, 10 + 5 * u(rng)), w = L / std::pow(10.0, 5 + u(rng));
    std::vector<Vec3> p = {Vec3::Zero(), Vec3(L, 4 * u(rng), 0), Vec3(1, w, 0), Vec3(1, 1, w)};
    if (trial % 2) {
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(3 * u(rng), Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized()).toRotationMatrix();
      for (Vec3& q : p) q = turn * q;
    }
    const Vec3 a = p[1] - p[0], b = p[2] - p[0], c = p[3] - p[0];
    long double volume =  // the reference, in long double
        ((long double)a.x() * ((long double)b.y() * c.z() - (long double)b.z() * c.y()) -
         (long double)a.y() * ((long double)b.x() * c.z() - (long double)b.z() * c.x()) +
         (long double)a.z() * ((long double)b.x() * c.y() - (long double)b.y() * c.x())) / 6;
    std::array<int, 4> tet{0, 1, 2, 3};
    if (volume < 0) {
      std::swap(tet[1], tet[2]);
      volume = -volume;
    }
    const Domain3 domain = tetrahedra_domain(p, {tet}, "thin tetrahedron");
    for (int n : {3, 12}) {
      PowerDiagram3 diagram;
      diagram.compute(box_sites(domain, n, rng), Eigen::VectorXd(), domain, DiagramOptions{1});
      double facet_area = 0;
      for (int i = 0; i < diagram.size(); ++i) {
        const CellView<3> cell = diagram.cell(i);
        for (int f = 0; f < cell.facet_count; ++f) facet_area += cell.facet[f].measure;
      }
      const Box<3>& box = domain.bounding_box();
      const double bound = 1e-9 * double(volume) + 1e-14 * (box.hi - box.lo).norm() * facet_area;
      const double error = double(std::abs(diagram.total_measure() - volume));
      CHECK(diagram.n_degenerate() == 0);
      CHECK_MESSAGE(error <= bound, "L " << L << " w " << w << " n " << n << ": relative " << error / double(volume));
      worst = std::max(worst, error / bound);
      worst_relative[trial % 2] = std::max(worst_relative[trial % 2], error / double(volume));
      ++cases;
    }
  }
  MESSAGE("thin tetrahedra: worst error / bound " << worst << "; worst relative error aligned " << worst_relative[0]
                                                   << ", turned " << worst_relative[1]);
  CHECK(worst_relative[1] <= 1e-9);  // turned: 1e-16 aspect, not aspect^2
  CHECK(cases == 80);
}
