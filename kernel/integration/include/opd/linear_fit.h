// The affine function P_i* that best fits f on a cell (rho-weighted L2).
//
// A LinearFit is a plain value: P(x) = value + slope . (x - center), with
// `center` the point it was fitted around (the cell's centroid), `value` the
// fit at that point (units of f) and `slope` its gradient (units of f per
// unit length). Empty cells carry the zero function.
#pragma once

#include <Eigen/Core>

#include "opd/geometry.h"

namespace opd {

// P(x) = value + slope . (x - center).
template <int D>
struct LinearFit {
  Vec<D> center = Vec<D>::Zero();
  double value = 0;
  Vec<D> slope = Vec<D>::Zero();
  double operator()(const Vec<D>& x) const { return value + slope.dot(x - center); }
};

}  // namespace opd
