// The convex polytope { x in box : normal_k . x <= offset_k for every k },
// computed by clipping one convex cell (the same clipper and the same output
// code as PowerDiagram, so a domain's pieces and the cells built in them agree
// to the last bit).
#pragma once

#include <vector>

#include "opd/geometry.h"
#include "opd/power_diagram.h"

namespace opd {

// Owns its arrays; view() points into them (valid while this object lives and
// is not modified).
template <int D>
struct ConvexPolytope {
  bool degenerate = false;  // 3D: a clip stayed ambiguous or a facet loop did not close
  std::vector<Vec<D>> vertex;
  std::vector<Facet> facet;  // tags: kDomainBoundary for the box faces, k for half-space k
  std::vector<int> loop;     // 3D facet loops (see CellView::loop)
  CellPart<D> part{};        // measure and centroid
  bool empty() const { return vertex.empty(); }
  CellView<D> view() const;
};

// Clipped in coordinates centred at the box's centre; the half-spaces in the
// given order. Each facet's neighbor field holds the index of its half-space,
// or kDomainBoundary for a face of the box.
template <int D>
ConvexPolytope<D> intersect_halfspaces(const Box<D>& box, const std::vector<HalfSpace<D>>& halfspaces);

// The vertices of facet k of a convex cell (2D: the edge's two ends; 3D: its loop).
template <int D>
std::vector<Vec<D>> facet_vertices(const CellView<D>& cell, int k);

}  // namespace opd
