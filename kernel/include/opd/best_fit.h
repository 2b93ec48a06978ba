// The rho-weighted L2 best linear fit of f on one cell, from quadrature samples.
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

// Accumulates the normal equations of min_P sum_q w_q (f_q - P(x_q))^2 in
// coordinates u = (x - center) / scale, which keeps them well conditioned
// whatever the cell's size and position (center: the cell's centroid, scale:
// its diameter or measure^(1/D)).
template <int D>
class BestFitPlane {
 public:
  BestFitPlane(const Vec<D>& center, double scale);
  // weight = quadrature weight * rho. Inline: it runs once per quadrature
  // point, and a hand-written lower-triangle update of the tiny fixed-size
  // system is several times cheaper than a generic rank update.
  void add(const Vec<D>& x, double weight, double f) {
    double basis[D + 1];
    basis[0] = 1;
    for (int a = 0; a < D; ++a) basis[a + 1] = (x[a] - center_[a]) * inverse_scale_;
    for (int i = 0; i < D + 1; ++i) {
      const double wb = weight * basis[i];
      rhs_[i] += wb * f;
      for (int j = 0; j <= i; ++j) normal_(i, j) += wb * basis[j];
    }
  }
  // Solves the small SPD system. If it is singular or nearly so (a sliver cell,
  // a cell where rho vanishes), returns the minimum-norm least-squares fit in
  // the scaled coordinates: the best fit in the cell's own dimension, no slope
  // across it (a constant, if need be).
  LinearFit<D> solve() const;

 private:
  Vec<D> center_;
  double scale_, inverse_scale_;
  Eigen::Matrix<double, D + 1, D + 1> normal_ = Eigen::Matrix<double, D + 1, D + 1>::Zero();
  Eigen::Matrix<double, D + 1, 1> rhs_ = Eigen::Matrix<double, D + 1, 1>::Zero();
};

}  // namespace opd
