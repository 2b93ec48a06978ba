#include "opd/mesh_cleanup.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Dense>

#include "mesh_support.h"
#include "opd/quadrature.h"

namespace opd {
namespace {

constexpr int kInterior = -2;  // loop_tag of an interior edge

double loop_area(const std::vector<Vec2>& p, const std::vector<int>& loop) {
  double twice = 0;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec2 &a = p[loop[k]], &b = p[loop[(k + 1) % loop.size()]];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return twice / 2;
}

Vec2 loop_centroid(const std::vector<Vec2>& p, const std::vector<int>& loop) {
  const Vec2 o = p[loop[0]];
  double area = 0;
  Vec2 m = Vec2::Zero();
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec2 a = p[loop[k]] - o, b = p[loop[(k + 1) % loop.size()]] - o;
    const double t = a.x() * b.y() - a.y() * b.x();
    area += t / 2;
    m += t / 6 * (a + b);
  }
  return area != 0 ? Vec2(m / area + o) : o;
}

double loop_diameter(const std::vector<Vec2>& p, const std::vector<int>& loop) {
  double d = 0;
  for (std::size_t a = 0; a < loop.size(); ++a)
    for (std::size_t b = a + 1; b < loop.size(); ++b) d = std::max(d, (p[loop[a]] - p[loop[b]]).norm());
  return d;
}

// Star-shaped with respect to a ball around the centroid, simple (no node twice), >= 3 nodes.
bool acceptable(const std::vector<Vec2>& p, const std::vector<int>& loop) {
  if (loop.size() < 3) return false;
  std::vector<int> sorted = loop;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return false;
  const double area = loop_area(p, loop);
  if (!(area > 0)) return false;
  const Vec2 c = loop_centroid(p, loop);
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec2 a = p[loop[k]] - c, b = p[loop[(k + 1) % loop.size()]] - c;
    if (!(a.x() * b.y() - a.y() * b.x() > 2e-6 * area)) return false;
  }
  return true;
}

// Drops repeated consecutive nodes of a loop and the tags of the edges of no length.
void drop_repeats(std::vector<int>& loop, std::vector<BoundaryTag>& tag) {
  for (bool changed = true; changed && loop.size() > 1;) {
    changed = false;
    for (std::size_t k = 0; k < loop.size(); ++k)
      if (loop[k] == loop[(k + 1) % loop.size()]) {
        loop.erase(loop.begin() + k);
        tag.erase(tag.begin() + k);
        changed = true;
        break;
      }
  }
}

PolytopalMesh2 rebuild(const std::vector<Vec2>& position, const std::vector<std::vector<int>>& loops,
                       const std::vector<std::vector<BoundaryTag>>& tags, const std::vector<int>& site) {
  PolytopalMesh2 m;
  std::vector<int> renumber(position.size(), -1);
  for (const auto& loop : loops)
    for (int v : loop)
      if (renumber[v] < 0) {
        renumber[v] = int(m.node.size());
        m.node.push_back(position[v]);
      }
  std::unordered_map<std::uint64_t, int> edge;
  for (std::size_t c = 0; c < loops.size(); ++c) {
    m.cell_site.push_back(site[c]);
    const std::vector<int>& loop = loops[c];
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const int a = renumber[loop[k]], b = renumber[loop[(k + 1) % loop.size()]];
      m.cell_node.push_back(a);
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::uint64_t(std::max(a, b));
      const auto ins = edge.emplace(key, m.face_count());
      if (ins.second) {
        m.face_node.insert(m.face_node.end(), {a, b});
        m.face_start.push_back(int(m.face_node.size()));
        m.face_cell.push_back({int(c), -1});
        m.face_tag.push_back(tags[c][k].id == kInterior ? BoundaryTag{} : tags[c][k]);
        m.cell_face.push_back(ins.first->second);
      } else {
        const int f = ins.first->second;
        if (m.face_cell[f][1] < 0) m.face_cell[f][1] = int(c);
        m.face_tag[f] = BoundaryTag{};
        m.cell_face.push_back(m.face_node[m.face_start[f]] == b ? ~f : f);
      }
    }
    m.cell_face_start.push_back(int(m.cell_face.size()));
    m.cell_node_start.push_back(int(m.cell_node.size()));
  }
  m.face_measure.resize(m.face_count());
  for (int f = 0; f < m.face_count(); ++f) m.face_measure[f] = face_measure_of<2>(m, f);
  m.cell_measure.resize(m.cell_count());
  m.cell_centroid.resize(m.cell_count());
  for (int c = 0; c < m.cell_count(); ++c) cell_measure_of<2>(m, c, m.cell_measure[c], m.cell_centroid[c]);
  return m;
}

double min_ratio(const PolytopalMesh2& m) {
  double r = INFINITY;
  for (int c = 0; c < m.cell_count(); ++c) {
    double shortest, diameter;
    cell_edges<2>(m, c, shortest, diameter);
    if (diameter > 0) r = std::min(r, shortest / diameter);
  }
  return m.cell_count() ? r : 0;
}

int count_short(const std::vector<Vec2>& p, const std::vector<std::vector<int>>& loops, double fraction) {
  int count = 0;
  for (const auto& loop : loops) {
    const double d = loop_diameter(p, loop);
    for (std::size_t k = 0; k < loop.size(); ++k)
      count += (p[loop[k]] - p[loop[(k + 1) % loop.size()]]).norm() < fraction * d;
  }
  return count;
}

}  // namespace

PolytopalMesh2 collapse_short_edges(const PolytopalMesh2& mesh, double fraction, CleanupReport* report_out) {
  if (!(fraction > 0 && fraction < 1))
    throw std::invalid_argument("collapse_short_edges: the fraction must be in (0, 1), got " + std::to_string(fraction));
  CleanupReport report;
  report.fraction = fraction;
  report.min_edge_ratio_before = min_ratio(mesh);
  std::vector<Vec2> p = mesh.node;
  const int nn = mesh.node_count(), nc = mesh.cell_count();
  std::vector<std::vector<int>> loops(nc);
  std::vector<std::vector<BoundaryTag>> tags(nc);
  std::vector<std::vector<int>> cells_of(nn);
  std::vector<char> on_boundary(nn, 0), fixed(nn, 0);
  for (int c = 0; c < nc; ++c) {
    for (int k = mesh.cell_node_start[c]; k < mesh.cell_node_start[c + 1]; ++k) {
      loops[c].push_back(mesh.cell_node[k]);
      cells_of[mesh.cell_node[k]].push_back(c);
    }
    for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) {
      const int f = mesh.cell_face[k] >= 0 ? mesh.cell_face[k] : ~mesh.cell_face[k];
      tags[c].push_back(mesh.is_boundary(f) ? mesh.face_tag[f] : BoundaryTag{kInterior, kInterior});
    }
  }
  // Boundary nodes; fixed where the boundary turns or its tag changes.
  std::vector<std::vector<int>> boundary_faces_of(nn);
  for (int f = 0; f < mesh.face_count(); ++f)
    if (mesh.is_boundary(f))
      for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k) {
        on_boundary[mesh.face_node[k]] = 1;
        boundary_faces_of[mesh.face_node[k]].push_back(f);
      }
  for (int v = 0; v < nn; ++v) {
    if (!on_boundary[v]) continue;
    const auto& bf = boundary_faces_of[v];
    if (bf.size() != 2) {
      fixed[v] = 1;
      continue;
    }
    const int* e0 = &mesh.face_node[mesh.face_start[bf[0]]];
    const int* e1 = &mesh.face_node[mesh.face_start[bf[1]]];
    const Vec2 d0 = p[e0[1]] - p[e0[0]], d1 = p[e1[1]] - p[e1[0]];
    const double cross = d0.x() * d1.y() - d0.y() * d1.x();
    const BoundaryTag &t0 = mesh.face_tag[bf[0]], &t1 = mesh.face_tag[bf[1]];
    fixed[v] = std::abs(cross) > 1e-12 * d0.norm() * d1.norm() || t0.id != t1.id || t0.group != t1.group;
  }
  report.short_edges_before = count_short(p, loops, fraction);

  // Candidates: edges below the fraction of a cell they bound, shortest first.
  struct Candidate {
    double length;
    int a, b;
  };
  std::vector<Candidate> candidate;
  std::vector<double> diameter(nc);
  for (int c = 0; c < nc; ++c) diameter[c] = loop_diameter(p, loops[c]);
  for (int f = 0; f < mesh.face_count(); ++f) {
    const int a = mesh.face_node[mesh.face_start[f]], b = mesh.face_node[mesh.face_start[f] + 1];
    double d = diameter[mesh.face_cell[f][0]];
    if (mesh.face_cell[f][1] >= 0) d = std::min(d, diameter[mesh.face_cell[f][1]]);
    const double length = (p[a] - p[b]).norm();
    if (length < fraction * d) candidate.push_back({length, a, b});
  }
  std::stable_sort(candidate.begin(), candidate.end(), [](const Candidate& x, const Candidate& y) { return x.length < y.length; });
  std::vector<int> alias(nn);
  std::iota(alias.begin(), alias.end(), 0);
  auto resolve = [&](int v) {
    while (alias[v] != v) v = alias[v];
    return v;
  };
  std::vector<int> affected;
  std::vector<std::vector<int>> saved_loops;
  std::vector<std::vector<BoundaryTag>> saved_tags;
  for (const Candidate& e : candidate) {
    int a = resolve(e.a), b = resolve(e.b);
    if (a == b) continue;
    // Still an edge of some cell?
    bool is_edge = false, boundary_edge = false;
    for (int c : cells_of[a]) {
      const auto& loop = loops[c];
      for (std::size_t k = 0; k < loop.size(); ++k)
        if ((loop[k] == a && loop[(k + 1) % loop.size()] == b) || (loop[k] == b && loop[(k + 1) % loop.size()] == a)) {
          is_edge = true;
          boundary_edge |= tags[c][k].id != kInterior;
        }
    }
    if (!is_edge) continue;
    // Where the merged node goes.
    Vec2 target;
    if (fixed[a] && fixed[b]) {
      ++report.skipped;
      continue;
    }
    if (on_boundary[a] && on_boundary[b]) {
      if (!boundary_edge) {  // a chord
        ++report.skipped;
        continue;
      }
      if (fixed[b]) std::swap(a, b);  // keep the fixed one (or a)
      target = p[a];
    } else if (on_boundary[a] || on_boundary[b]) {
      if (on_boundary[b]) std::swap(a, b);
      target = p[a];
    } else {
      target = 0.5 * (p[a] + p[b]);
    }
    // Tentative: b becomes a, a moves to target.
    affected = cells_of[a];
    affected.insert(affected.end(), cells_of[b].begin(), cells_of[b].end());
    std::sort(affected.begin(), affected.end());
    affected.erase(std::unique(affected.begin(), affected.end()), affected.end());
    saved_loops.clear();
    saved_tags.clear();
    for (int c : affected) {
      saved_loops.push_back(loops[c]);
      saved_tags.push_back(tags[c]);
    }
    const Vec2 old_a = p[a];
    p[a] = target;
    bool ok = true;
    for (int c : affected) {
      for (int& v : loops[c])
        if (v == b) v = a;
      drop_repeats(loops[c], tags[c]);
      ok = ok && acceptable(p, loops[c]);
    }
    if (!ok) {
      p[a] = old_a;
      for (std::size_t k = 0; k < affected.size(); ++k) {
        loops[affected[k]] = saved_loops[k];
        tags[affected[k]] = saved_tags[k];
      }
      ++report.skipped;
      continue;
    }
    alias[b] = a;
    cells_of[a] = affected;
    cells_of[b].clear();
    on_boundary[a] = on_boundary[a] || on_boundary[b];
    fixed[a] = fixed[a] || fixed[b];
    ++report.collapsed;
  }
  std::vector<int> site(mesh.cell_site.begin(), mesh.cell_site.end());
  PolytopalMesh2 out = rebuild(p, loops, tags, site);
  report.short_edges_after = count_short(p, loops, fraction);
  report.min_edge_ratio_after = min_ratio(out);
  if (report_out) *report_out = report;
  return out;
}

double partition_energy(const PolytopalMesh2& mesh, const ScalarField& f, const ScalarField* rho, int degree,
                        std::vector<double>* cell_energy) {
  const SimplexRule& rule = triangle_rule(degree);
  std::vector<double> x, y, w, fv, rv;
  double total = 0;
  if (cell_energy) cell_energy->assign(mesh.cell_count(), 0.0);
  for (int c = 0; c < mesh.cell_count(); ++c) {
    const Vec2 centre = mesh.cell_centroid[c];
    x.clear();
    y.clear();
    w.clear();
    const int n = mesh.cell_node_start[c + 1] - mesh.cell_node_start[c];
    const int* loop = &mesh.cell_node[mesh.cell_node_start[c]];
    for (int k = 0; k < n; ++k) {
      const Vec2 &a = mesh.node[loop[k]], &b = mesh.node[loop[(k + 1) % n]];
      const Vec2 u = a - centre, v = b - centre;
      const double area = 0.5 * (u.x() * v.y() - u.y() * v.x());
      for (int q = 0; q < rule.size(); ++q) {
        const Vec2 pt = centre + rule.a[q] * u + rule.b[q] * v;
        x.push_back(pt.x());
        y.push_back(pt.y());
        w.push_back(area * rule.weight[q]);
      }
    }
    const int m = int(x.size());
    fv.resize(m);
    f.values(PointBatch{x.data(), y.data(), nullptr, m}, fv.data());
    if (rho) {
      rv.resize(m);
      rho->values(PointBatch{x.data(), y.data(), nullptr, m}, rv.data());
      for (int q = 0; q < m; ++q) w[q] *= rv[q];
    }
    // Best linear fit in scaled coordinates, then its error.
    const double scale = std::max(std::sqrt(std::abs(mesh.cell_measure[c])), 1e-300);
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (int q = 0; q < m; ++q) {
      const Eigen::Vector3d phi(1, (x[q] - centre.x()) / scale, (y[q] - centre.y()) / scale);
      normal += w[q] * phi * phi.transpose();
      rhs += w[q] * fv[q] * phi;
    }
    const Eigen::Vector3d coef = normal.ldlt().solve(rhs);
    double e = 0;
    for (int q = 0; q < m; ++q) {
      const double pq = coef[0] + coef[1] * (x[q] - centre.x()) / scale + coef[2] * (y[q] - centre.y()) / scale;
      e += w[q] * (fv[q] - pq) * (fv[q] - pq);
    }
    if (cell_energy) (*cell_energy)[c] = e;
    total += e;
  }
  return total;
}

}  // namespace opd
