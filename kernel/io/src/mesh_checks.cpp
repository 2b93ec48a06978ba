#include "mesh_checks.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "opd/box_index.h"

namespace opd {
namespace {

// Signed measure (times 2 or 6) of cell k.
double signed_measure(const SimplexMesh& m, int k) {
  const auto& c = m.cells[k];
  const Vec3 &a = m.points[c[0]], &b = m.points[c[1]], &d = m.points[c[2]];
  if (m.dimension == 2) return (b.x() - a.x()) * (d.y() - a.y()) - (b.y() - a.y()) * (d.x() - a.x());
  return (b - a).dot((d - a).cross(m.points[c[3]] - a));
}

// One orientation for all cells: flip all if the mesh is negatively oriented;
// an element against the majority is inverted, a flat one degenerate.
}  // namespace

void orient(SimplexMesh& m, const std::string& name) {
  const int n = int(m.cells.size());
  int positive = 0;
  double scale = 0;
  for (const Vec3& p : m.points) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  for (int k = 0; k < n; ++k) positive += signed_measure(m, k) > 0;
  const bool flip = 2 * positive < n;
  const char* kind = m.dimension == 2 ? "triangle" : "tetrahedron";
  for (int k = 0; k < n; ++k) {
    const double s = signed_measure(m, k);
    const auto& c = m.cells[k];
    double extent = 0;
    for (int v = 0; v <= m.dimension; ++v) extent = std::max(extent, (m.points[c[v]] - m.points[c[0]]).norm());
    const std::string at = m.cell_file[0] + ":" + std::to_string(m.cell_line[k]) + ": ";
    if (!(std::abs(s) > 1e-13 * std::pow(extent, m.dimension)))
      throw std::invalid_argument(at + kind + " " + std::to_string(k + 1) + " is degenerate (zero " +
                                  (m.dimension == 2 ? "area)" : "volume)"));
    if ((s > 0) == flip)
      throw std::invalid_argument(at + kind + " " + std::to_string(k + 1) + " is inverted (its orientation disagrees with " +
                                  std::to_string(flip ? n - positive : positive) + " of the " + std::to_string(n) +
                                  " elements)");
  }
  if (flip)
    for (auto& c : m.cells) std::swap(c[0], c[1]);
  (void)name;
}

namespace {

// Where node p / element k was read ("FILE:LINE"), for messages. A mesh built
// in code may have no point lines: then the node is named by its index.
std::string node_at(const SimplexMesh& m, int p) {
  if (p < int(m.point_line.size()) && !m.point_file.empty()) return m.point_file + ":" + std::to_string(m.point_line[p]);
  return m.cell_file[0] + ": node " + std::to_string(p + 1);
}
std::string element_at(const SimplexMesh& m, int k) { return m.cell_file[0] + ":" + std::to_string(m.cell_line[k]); }

template <int D>
Vec<D> point(const SimplexMesh& m, int p) {
  return m.points[p].head<D>();
}

template <int D>
Box<D> element_box(const SimplexMesh& m, int k) {
  Box<D> b{point<D>(m, m.cells[k][0]), point<D>(m, m.cells[k][0])};
  for (int v = 1; v <= D; ++v) {
    b.lo = b.lo.cwiseMin(point<D>(m, m.cells[k][v]));
    b.hi = b.hi.cwiseMax(point<D>(m, m.cells[k][v]));
  }
  return b;
}

// Two nodes used by elements at one position (within 1e-12 of the mesh's
// extent): the elements on them overlap or are stacked (the fuzz_mesh_reader
// finding: triangles (1,2,3) and (1,2,4) with nodes 3 and 4 coincident share
// edge (1,2) as if it were interior, and the domain counted their area twice).
// Found through a box index of the nodes: O(n) for a mesh, not all pairs.
template <int D>
void check_coincident_nodes(const SimplexMesh& m) {
  std::vector<int> used;
  for (const auto& c : m.cells)
    for (int v = 0; v <= D; ++v) used.push_back(c[v]);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::vector<Box<D>> boxes;
  for (int p : used) boxes.push_back(Box<D>{point<D>(m, p), point<D>(m, p)});
  Box<D> bounds = boxes[0];
  for (const Box<D>& b : boxes) {
    bounds.lo = bounds.lo.cwiseMin(b.lo);
    bounds.hi = bounds.hi.cwiseMax(b.hi);
  }
  const double tolerance = 1e-12 * (bounds.hi - bounds.lo).maxCoeff();
  const BoxIndex<D> index(boxes);
  std::vector<int> found;
  // Report the pair whose later node comes first in the file: the error names
  // the first line a user would have to look at.
  int worst_second = -1, worst_first = -1;
  for (int k = 0; k < int(used.size()); ++k) {
    const Vec<D> margin = Vec<D>::Constant(tolerance);
    index.overlapping(Box<D>{boxes[k].lo - margin, boxes[k].hi + margin}, found);
    for (int j : found) {
      if (j >= k) continue;  // each pair once, k the later node (used is ascending)
      if (worst_second < 0 || used[k] < worst_second || (used[k] == worst_second && used[j] < worst_first)) {
        worst_second = used[k];
        worst_first = used[j];
      }
    }
  }
  if (worst_second >= 0)
    throw std::invalid_argument(node_at(m, worst_second) + ": this node coincides with the node at " +
                                node_at(m, worst_first) + " (within 1e-12 of the mesh's extent) and both are used by "
                                "elements: elements on duplicated nodes overlap or are disconnected; merge the nodes");
}

// Two elements on the same set of nodes (in any order).
void check_duplicate_elements(const SimplexMesh& m) {
  const int corners = m.dimension + 1;
  std::vector<std::pair<std::array<int, 4>, int>> keys;
  for (int k = 0; k < int(m.cells.size()); ++k) {
    std::array<int, 4> key = m.cells[k];
    if (corners == 3) key[3] = -1;  // unused slot: equal for all triangles
    std::sort(key.begin(), key.end());
    keys.push_back({key, k});
  }
  std::sort(keys.begin(), keys.end());
  int first = -1, second = -1;
  for (std::size_t a = 1; a < keys.size(); ++a)
    if (keys[a].first == keys[a - 1].first && (second < 0 || keys[a].second < second)) {
      first = keys[a - 1].second;
      second = keys[a].second;
    }
  if (second >= 0)
    throw std::invalid_argument(element_at(m, second) + ": this element uses the same nodes as the element at " +
                                element_at(m, first) + " (duplicate element)");
}

// Whether two simplices (D + 1 vertices each) have intersecting interiors, by
// the separating axis theorem: convex polytopes have disjoint interiors iff
// some axis has the one's projection wholly on one side of the other's, and
// the candidate axes (the facet normals of their Minkowski difference) are the
// facet normals of both and, in 3D, the cross products of an edge of each.
// Projections that overlap by rounding only count as separated, so elements
// sharing a facet, an edge or a vertex (identical projections of the shared
// points, up to the rounding of the axis) are not overlapping. An axis from
// two vectors u, v is n = u x v; its direction is known to about
// eps |u| |v| / |n|, so the tolerance grows as the two vectors get parallel.
template <int D>
bool interiors_overlap(const std::array<Vec<D>, D + 1>& a_world, const std::array<Vec<D>, D + 1>& b_world) {
  // Coordinates relative to one vertex: rounding is relative to the pair's size,
  // not to the distance from the origin (shared points still map to equal values).
  const Vec<D> origin = a_world[0];
  std::array<Vec<D>, D + 1> a, b;
  double scale = 0, magnitude = 0;
  for (int v = 0; v <= D; ++v) {
    a[v] = a_world[v] - origin;
    b[v] = b_world[v] - origin;
    scale = std::max({scale, a[v].norm(), b[v].norm()});
    magnitude = std::max({magnitude, a_world[v].cwiseAbs().maxCoeff(), b_world[v].cwiseAbs().maxCoeff()});
  }
  constexpr double eps = std::numeric_limits<double>::epsilon();
  // Translating by `origin` rounds by eps * magnitude; an axis adds its own error.
  auto separates = [&](const Vec<D>& n, double quality) {
    const double tolerance = 64 * eps * scale / quality + 4 * eps * magnitude;
    double a_lo = INFINITY, a_hi = -INFINITY, b_lo = INFINITY, b_hi = -INFINITY;
    for (int v = 0; v <= D; ++v) {
      const double pa = n.dot(a[v]), pb = n.dot(b[v]);
      a_lo = std::min(a_lo, pa);
      a_hi = std::max(a_hi, pa);
      b_lo = std::min(b_lo, pb);
      b_hi = std::max(b_hi, pb);
    }
    return a_hi - b_lo <= tolerance || b_hi - a_lo <= tolerance;
  };
  if constexpr (D == 2) {
    for (const auto* s : {&a, &b})
      for (int v = 0; v < 3; ++v) {
        const Vec2 e = (*s)[(v + 1) % 3] - (*s)[v];
        if (separates(Vec2(e.y(), -e.x()) / e.norm(), 1)) return false;
      }
    return true;
  } else {
    static constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    auto axis = [&](const Vec3& u, const Vec3& v, bool skip_parallel) {
      const Vec3 n = u.cross(v);
      const double length = n.norm(), quality = length / (u.norm() * v.norm());
      // Nearly parallel edges span no facet of the Minkowski difference worth
      // testing (exactly parallel ones span none); their n is mostly rounding.
      if (!(quality > (skip_parallel ? 1e-6 : 0))) return false;
      return separates(n / length, quality);
    };
    for (const auto* s : {&a, &b})
      for (const auto& f : kFace)
        if (axis((*s)[f[1]] - (*s)[f[0]], (*s)[f[2]] - (*s)[f[0]], false)) return false;
    for (const auto& ea : kEdge)
      for (const auto& eb : kEdge)
        if (axis(a[ea[1]] - a[ea[0]], b[eb[1]] - b[eb[0]], true)) return false;
    return true;
  }
}

// Any two elements whose interiors intersect. Candidates are the pairs whose
// boxes overlap, from a box index of the elements (O(n k), k the elements near
// one), not all pairs.
template <int D>
void check_overlapping_elements(const SimplexMesh& m) {
  const int n = int(m.cells.size());
  std::vector<Box<D>> boxes;
  for (int k = 0; k < n; ++k) boxes.push_back(element_box<D>(m, k));
  const BoxIndex<D> index(boxes);
  std::vector<int> found;
  auto corners = [&](int k) {
    std::array<Vec<D>, D + 1> c;
    for (int v = 0; v <= D; ++v) c[v] = point<D>(m, m.cells[k][v]);
    return c;
  };
  for (int k = 0; k < n; ++k) {
    index.overlapping(boxes[k], found);
    const auto ck = corners(k);
    for (int j : found) {
      if (j <= k || !interiors_overlap<D>(ck, corners(j))) continue;
      throw std::invalid_argument(element_at(m, j) + ": elements at " + element_at(m, k) + " and " + element_at(m, j) +
                                  " overlap (their interiors intersect)");
    }
  }
}

// The checks of the header, after orient() (no flat element is left).
}  // namespace

template <int D>
void check_overlaps(const SimplexMesh& m) {
  check_coincident_nodes<D>(m);
  check_duplicate_elements(m);
  check_overlapping_elements<D>(m);
}


template void check_overlaps<2>(const SimplexMesh&);
template void check_overlaps<3>(const SimplexMesh&);

}  // namespace opd
