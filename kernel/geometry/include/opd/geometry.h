// Small geometric vocabulary shared by the whole kernel.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace opd {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;
using Vec2 = Vec<2>;
using Vec3 = Vec<3>;

// Sites of a D-dimensional problem: one column per site (memory x0 y0 x1 y1 ...).
template <int D>
using Points = Eigen::Matrix<double, D, Eigen::Dynamic>;

// Neighbour id of a cell facet that lies on the domain boundary.
constexpr int kDomainBoundary = -1;
// Tag of a facet on the interface between two convex pieces of a non-convex
// domain: both sides are in the domain, so it is neither a neighbour nor a
// boundary (it only splits a restricted cell into convex parts).
constexpr int kInteriorFace = -3;

// Axis-aligned box [lo, hi].
template <int D>
struct Box {
  Vec<D> lo, hi;
  double measure() const { return (hi - lo).prod(); }
};

// Closed half-space { x : normal . x <= offset }.
template <int D>
struct HalfSpace {
  Vec<D> normal;
  double offset;
};

}  // namespace opd
