// Quadrature points over a power cell and over its facets.
//
// Cells are fanned from a point of their own (never from the site, which may
// lie outside its cell): in 2D triangles (c, v_k, v_k+1) from the centroid c
// over every edge (half as wide as a vertex fan's: see the .cpp), in 3D
// tetrahedra from the cell's first vertex to a fan of every facet not
// containing it (PowerDiagram puts first the vertex whose facets hold the
// most triangles: fewer tetrahedra, and 3D pays for every one).
// Facets: Gauss–Legendre on 2D edges, a fan of triangles on 3D polygons.
// A restricted cell of several convex parts is fanned part by part.
#pragma once

#include <algorithm>
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "opd/power_diagram.h"
#include "opd/quadrature.h"
#include "opd/scalar_field.h"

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
// measure of the simplex). The first size() entries of each array are the
// points; the arrays are storage, longer than that, and keep it between uses
// (growing them by a resize per simplex was 7% of a 2D evaluation).
struct QuadraturePoints {
  SampleBuffer x, y, z, weight;
  // Scratch of append_cell_points (3D: per vertex and per facet of a cell).
  SampleBuffer edges;
  std::vector<char> skip;
  int size() const { return count_; }
  void clear() { count_ = 0; }
  // Makes room for `count` more points, to be written in place; returns the
  // index of the first.
  int extend(int count) {
    const int first = count_;
    count_ += count;
    if (std::size_t(count_) > weight.size()) grow();
    return first;
  }
  void shrink(int count) { count_ = count; }  // drops the points from `count` on
  void push(double px, double py, double pz, double w) {
    const int k = extend(1);
    x[k] = px;
    y[k] = py;
    z[k] = pz;
    weight[k] = w;
  }

 private:
  void grow() {
    const std::size_t n = std::max<std::size_t>(count_, 2 * weight.size());
    x.resize(n);
    y.resize(n);
    z.resize(n);
    weight.resize(n);
  }
  int count_ = 0;
};

// The rule a D-dimensional cell's simplices take: a triangle rule in 2D, a
// tetrahedron rule in 3D, of degree >= `degree` (quadrature.h).
template <int D>
const SimplexRule& simplex_rule(int degree) {
  return D == 2 ? triangle_rule(degree) : tetrahedron_rule(degree);
}

// Points as a field's batch: the first size() points of `q`, or n points given
// by coordinate arrays (z ignored in 2D: the batch's z is null there).
template <int D>
PointBatch point_batch(const QuadraturePoints& q) {
  return PointBatch{q.x.data(), q.y.data(), D == 3 ? q.z.data() : nullptr, q.size()};
}
template <int D>
PointBatch point_batch(const double* x, const double* y, const double* z, int n) {
  return PointBatch{x, y, D == 3 ? z : nullptr, n};
}

// Appends the points of `cell` (empty cells add none). `rule` is a triangle
// rule in 2D, a tetrahedron rule in 3D. With a `map` B the points are placed
// at B y for each point y of the cell, their weights unchanged (the measures
// of the cell's own simplices): sums over them integrate g(B y) over the cell.
template <int D>
void append_cell_points(const CellView<D>& cell, const SimplexRule& rule, QuadraturePoints& out,
                        const Eigen::Matrix<double, D, D>* map = nullptr);

// Appends the points of facet f of `cell` (0 <= f < facet_count, over all its
// parts). 2D uses `segment`, 3D `triangle`; `map` as in append_cell_points.
template <int D>
void append_facet_points(const CellView<D>& cell, int f, const SegmentRule& segment,
                         const SimplexRule& triangle, QuadraturePoints& out,
                         const Eigen::Matrix<double, D, D>* map = nullptr);

}  // namespace opd
