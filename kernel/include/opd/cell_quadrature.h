// Quadrature points over a power cell and over its facets.
//
// Cells are fanned from one of their own vertices (never from the site, which
// may lie outside its cell): triangles (v0, v_k, v_k+1) in 2D, tetrahedra from
// the cell's first vertex to a fan of every facet not containing it in 3D.
// Facets: Gauss–Legendre on 2D edges, a fan of triangles on 3D polygons.
// A restricted cell of several convex parts is fanned part by part.
#pragma once

#include <vector>

#include "opd/power_diagram.h"
#include "opd/quadrature.h"

namespace opd {

// Structure-of-arrays sample points with weights (quadrature weight times the
// measure of the simplex). Buffers keep their capacity between uses.
struct QuadraturePoints {
  std::vector<double> x, y, z, weight;
  int size() const { return int(weight.size()); }
  void clear() {
    x.clear();
    y.clear();
    z.clear();
    weight.clear();
  }
};

// Appends the points of `cell` (empty cells add none). `rule` is a triangle
// rule in 2D, a tetrahedron rule in 3D.
template <int D>
void append_cell_points(const CellView<D>& cell, const SimplexRule& rule, QuadraturePoints& out);

// Appends the points of facet f of `cell` (0 <= f < facet_count, over all its
// parts). 2D uses `segment`, 3D `triangle`.
template <int D>
void append_facet_points(const CellView<D>& cell, int f, const SegmentRule& segment,
                         const SimplexRule& triangle, QuadraturePoints& out);

}  // namespace opd
