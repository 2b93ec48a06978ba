// Quadrature points over a power cell and over its facets.
//
// Cells are fanned from one of their own vertices (never from the site, which
// may lie outside its cell): triangles (v0, v_k, v_k+1) in 2D, tetrahedra from
// the cell's first vertex to a fan of every facet not containing it in 3D
// (PowerDiagram puts first the vertex whose facets hold the most triangles).
// Facets: Gauss–Legendre on 2D edges, a fan of triangles on 3D polygons.
// A restricted cell of several convex parts is fanned part by part.
#pragma once

#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "opd/power_diagram.h"
#include "opd/quadrature.h"

namespace opd {

// Leaves elements that a resize adds uninitialized (it value-initializes
// nothing): buffers that are grown, then written in full. Zero-filling the
// quadrature points first was 8% of a 3D evaluation's instructions.
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using SampleBuffer = std::vector<double, UninitializedAllocator<double>>;

// Structure-of-arrays sample points with weights (quadrature weight times the
// measure of the simplex). Buffers keep their capacity between uses.
struct QuadraturePoints {
  SampleBuffer x, y, z, weight;
  int size() const { return int(weight.size()); }
  void clear() {
    x.clear();
    y.clear();
    z.clear();
    weight.clear();
  }
  // Makes room for `count` more points; returns the index of the first.
  // (Filling them in place halved the cost of fanning a 3D cell against a
  // push_back per coordinate.)
  int extend(int count) {
    const std::size_t first = weight.size();
    x.resize(first + count);
    y.resize(first + count);
    z.resize(first + count);
    weight.resize(first + count);
    return int(first);
  }
  void shrink(int count) {  // drops the points from `count` on
    x.resize(count);
    y.resize(count);
    z.resize(count);
    weight.resize(count);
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
