#include "convex_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace opd {
namespace {

// Planes equal (same side) or reversed (an interface) within the tolerances.
template <int D>
bool same_plane(const HalfSpace<D>& a, const HalfSpace<D>& b, double tolerance) {
  return a.normal.dot(b.normal) > 1 - 1e-12 && std::abs(a.offset - b.offset) <= tolerance;
}
template <int D>
bool reversed_plane(const HalfSpace<D>& a, const HalfSpace<D>& b, double tolerance) {
  return a.normal.dot(b.normal) < -(1 - 1e-12) && std::abs(a.offset + b.offset) <= tolerance;
}

// Every vertex of `cell` inside every plane of `other` but `skip`.
template <int D>
bool inside_all_but(const MeshCell<D>& cell, const MeshCell<D>& other, std::size_t skip,
                    const std::vector<Vec<D>>& points, double tolerance) {
  for (std::size_t p = 0; p < other.plane.size(); ++p) {
    if (p == skip) continue;
    for (int v : cell.vertex)
      if (other.plane[p].normal.dot(points[v]) > other.plane[p].offset + tolerance) return false;
  }
  return true;
}

// The union of a and b if it is convex (see the header), else false.
template <int D>
bool try_merge(const MeshCell<D>& a, const MeshCell<D>& b, const std::vector<Vec<D>>& points, double tolerance,
               MeshCell<D>& merged) {
  std::size_t interface_a = 0, interface_b = 0;
  int interfaces = 0;
  for (std::size_t i = 0; i < a.plane.size(); ++i)
    for (std::size_t j = 0; j < b.plane.size(); ++j)
      if (reversed_plane<D>(a.plane[i], b.plane[j], tolerance)) {
        interface_a = i;
        interface_b = j;
        ++interfaces;
      }
  if (interfaces != 1 || a.tag[interface_a] != kInteriorFace || b.tag[interface_b] != kInteriorFace) return false;
  if (!inside_all_but<D>(b, a, interface_a, points, tolerance) || !inside_all_but<D>(a, b, interface_b, points, tolerance))
    return false;
  merged = MeshCell<D>{};
  for (std::size_t i = 0; i < a.plane.size(); ++i)
    if (i != interface_a) {
      merged.plane.push_back(a.plane[i]);
      merged.tag.push_back(a.tag[i]);
    }
  const std::size_t from_a = merged.plane.size();
  for (std::size_t j = 0; j < b.plane.size(); ++j) {
    if (j == interface_b) continue;
    std::size_t k = 0;
    while (k < from_a && !same_plane<D>(merged.plane[k], b.plane[j], tolerance)) ++k;
    if (k < from_a) {
      if (merged.tag[k] != b.tag[j]) return false;  // one facet, part boundary, part interface
      continue;
    }
    merged.plane.push_back(b.plane[j]);
    merged.tag.push_back(b.tag[j]);
  }
  std::set_union(a.vertex.begin(), a.vertex.end(), b.vertex.begin(), b.vertex.end(),
                 std::back_inserter(merged.vertex));
  merged.measure = a.measure + b.measure;
  return true;
}

}  // namespace

template <int D>
std::vector<MeshCell<D>> merge_convex_cells(std::vector<MeshCell<D>> cells,
                                            const std::vector<std::pair<int, int>>& adjacent,
                                            const std::vector<Vec<D>>& points, double tolerance) {
  // Union-find over the input cells; cells[root] holds the merged polytope.
  std::vector<int> parent(cells.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  MeshCell<D> merged;
  for (const auto& [first, second] : adjacent) {
    const int a = root(first), b = root(second);
    if (a == b || !try_merge<D>(cells[a], cells[b], points, tolerance, merged)) continue;
    const int keep = std::min(a, b), drop = std::max(a, b);
    cells[keep] = std::move(merged);
    cells[drop] = MeshCell<D>{};
    parent[drop] = keep;
  }
  std::vector<MeshCell<D>> pieces;
  for (std::size_t c = 0; c < cells.size(); ++c)
    if (root(int(c)) == int(c)) pieces.push_back(std::move(cells[c]));
  return pieces;
}

template std::vector<MeshCell<2>> merge_convex_cells<2>(std::vector<MeshCell<2>>, const std::vector<std::pair<int, int>>&,
                                                        const std::vector<Vec<2>>&, double);
template std::vector<MeshCell<3>> merge_convex_cells<3>(std::vector<MeshCell<3>>, const std::vector<std::pair<int, int>>&,
                                                        const std::vector<Vec<3>>&, double);

}  // namespace opd
