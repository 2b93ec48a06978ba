#include "opd/best_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace opd {

template <int D>
BestFitPlane<D>::BestFitPlane(const Vec<D>& center, double scale)
    : center_(center), scale_(scale > 0 ? scale : 1.0), inverse_scale_(1 / scale_) {}

template <int D>
LinearFit<D> BestFitPlane<D>::solve() const {
  using Matrix = Eigen::Matrix<double, D + 1, D + 1>;
  using Vector = Eigen::Matrix<double, D + 1, 1>;
  const Matrix normal = normal_.template selfadjointView<Eigen::Lower>();
  Vector coefficients = Vector::Zero();
  const double mass = normal(0, 0);
  if (mass > 0) {
    // Well conditioned in scaled coordinates unless the cell is (nearly) flat:
    // then LDLT's pivots collapse relative to the mass and the eigen-solve below
    // drops the flat directions.
    const Eigen::LDLT<Matrix> ldlt(normal);
    const auto pivots = ldlt.vectorD();
    if (ldlt.info() == Eigen::Success && pivots.minCoeff() > 1e-10 * pivots.maxCoeff()) {
      coefficients = ldlt.solve(rhs_);
    } else {
      const Eigen::SelfAdjointEigenSolver<Matrix> eigen(normal);
      const auto& values = eigen.eigenvalues();
      const double keep = 1e-10 * values.maxCoeff();
      for (int k = 0; k < D + 1; ++k)
        if (values[k] > keep)
          coefficients += (eigen.eigenvectors().col(k).dot(rhs_) / values[k]) * eigen.eigenvectors().col(k);
    }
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
