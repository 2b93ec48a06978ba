#include "opd/halfspace_intersection.h"

#include "convex_cell_output.h"

namespace opd {

template <int D>
CellView<D> ConvexPolytope<D>::view() const {
  CellView<D> v;
  v.empty = vertex.empty();
  v.degenerate = degenerate;
  v.measure = part.measure;
  v.centroid = part.centroid;
  v.vertex_count = int(vertex.size());
  v.vertex = vertex.data();
  v.facet_count = int(facet.size());
  v.facet = facet.data();
  v.loop = loop.data();
  v.part_count = v.empty ? 0 : 1;
  v.parts = nullptr;
  return v;
}

template <int D>
ConvexPolytope<D> intersect_halfspaces(const Box<D>& box, const std::vector<HalfSpace<D>>& halfspaces) {
  const Vec<D> x = 0.5 * (box.lo + box.hi);
  CellOf<D> cell;
  cell.reset(box.lo - x, box.hi - x, nullptr);
  // A plane that cannot reach the cell's bounding ball (radius from x) cuts nothing.
  const double r2 = cell.max_squared_radius();
  for (std::size_t k = 0; k < halfspaces.size() && !cell.empty(); ++k) {
    const HalfSpace<D>& h = halfspaces[k];
    const double offset = h.offset - h.normal.dot(x);
    if (offset >= 0 && offset * offset >= r2) continue;
    cell.clip(h.normal, offset, int(k));
  }
  ConvexPolytope<D> out;
  if (cell.empty()) return out;
  FacetScratch scratch;
  out.degenerate = !append_convex<D>(cell, x, out, scratch, out.part);
  if constexpr (D == 3) out.degenerate = out.degenerate || cell.degenerate_clips() > 0;
  return out;
}

template <int D>
std::vector<Vec<D>> facet_vertices(const CellView<D>& cell, int k) {
  if constexpr (D == 2) return {cell.vertex[k], cell.vertex[(k + 1) % cell.vertex_count]};
  std::vector<Vec<D>> v;
  for (int j = 0; j < cell.facet[k].size; ++j) v.push_back(cell.vertex[cell.loop[cell.facet[k].first + j]]);
  return v;
}

template struct ConvexPolytope<2>;
template struct ConvexPolytope<3>;
template ConvexPolytope<2> intersect_halfspaces<2>(const Box<2>&, const std::vector<HalfSpace<2>>&);
template ConvexPolytope<3> intersect_halfspaces<3>(const Box<3>&, const std::vector<HalfSpace<3>>&);
template std::vector<Vec<2>> facet_vertices<2>(const CellView<2>&, int);
template std::vector<Vec<3>> facet_vertices<3>(const CellView<3>&, int);

}  // namespace opd
