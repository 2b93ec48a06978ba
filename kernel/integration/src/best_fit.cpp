#include "opd/best_fit.h"

#include <algorithm>

#include "opd/symmetric_eigen.h"

namespace opd {

template <int D>
BestFitPlane<D>::BestFitPlane(const Vec<D>& center, double scale)
    : center_(center), scale_(scale > 0 ? scale : 1.0), inverse_scale_(1 / scale_) {}

namespace {

// LDL^T without pivoting of the (lower triangle of the) small SPD normal
// matrix, solving for `x`. False if a pivot collapses relative to the largest
// (a (nearly) flat cell). Eigen's pivoting LDLT cost 2% of an optimizer run for
// a system that, in the cell's scaled coordinates, needs no pivoting.
template <int N>
bool solve_unpivoted(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, 1>& b,
                     Eigen::Matrix<double, N, 1>& x) {
  double l[N][N], d[N];
  for (int j = 0; j < N; ++j) {
    double dj = a(j, j);
    for (int k = 0; k < j; ++k) dj -= l[j][k] * l[j][k] * d[k];
    d[j] = dj;
    if (!(dj > 0)) return false;
    for (int i = j + 1; i < N; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= l[i][k] * l[j][k] * d[k];
      l[i][j] = v / dj;
    }
  }
  double largest = d[0], smallest = d[0];
  for (int j = 1; j < N; ++j) {
    largest = std::max(largest, d[j]);
    smallest = std::min(smallest, d[j]);
  }
  if (!(smallest > 1e-10 * largest)) return false;
  for (int i = 0; i < N; ++i) {
    double v = b[i];
    for (int k = 0; k < i; ++k) v -= l[i][k] * x[k];
    x[i] = v;
  }
  for (int i = 0; i < N; ++i) x[i] /= d[i];
  for (int i = N - 1; i >= 0; --i) {
    double v = x[i];
    for (int k = i + 1; k < N; ++k) v -= l[k][i] * x[k];
    x[i] = v;
  }
  return true;
}

}  // namespace

template <int D>
LinearFit<D> BestFitPlane<D>::solve() const {
  using Matrix = Eigen::Matrix<double, D + 1, D + 1>;
  using Vector = Eigen::Matrix<double, D + 1, 1>;
  Vector coefficients = Vector::Zero();
  if (normal_(0, 0) > 0 && !solve_unpivoted<D + 1>(normal_, rhs_, coefficients)) {
    // Flat or nearly flat (a sliver cell, rho vanishing on part of it): the
    // eigen-solve drops the flat directions.
    const Matrix normal = normal_.template selfadjointView<Eigen::Lower>();
    const SymmetricEigen<D + 1> eigen = symmetric_eigen<D + 1>(normal);
    const auto& values = eigen.values;
    const double keep = 1e-10 * values.maxCoeff();
    coefficients.setZero();
    for (int k = 0; k < D + 1; ++k)
      if (values[k] > keep)
        coefficients += (eigen.vectors.col(k).dot(rhs_) / values[k]) * eigen.vectors.col(k);
  }
  LinearFit<D> fit;
  fit.center = center_;
  fit.value = coefficients[0];
  fit.slope = coefficients.template tail<D>() / scale_;
  return fit;
}

template class BestFitPlane<2>;
template class BestFitPlane<3>;

}  // namespace opd
