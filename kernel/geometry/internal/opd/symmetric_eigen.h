// Eigen-decomposition of a small symmetric matrix, compiled once.
//
// Eigen's SelfAdjointEigenSolver is instantiated here, in one translation unit
// (src/symmetric_eigen.cpp), for the fixed sizes the library uses: each
// instantiation costs seconds of optimizing at -O3, and seven files used to
// pay for it. The solver is Eigen's, called as before, so the results are
// bit for bit those of calling it inline.
#pragma once

#include <Eigen/Core>

namespace opd {

template <int N>
struct SymmetricEigen {
  Eigen::Matrix<double, N, 1> values;   // ascending, as Eigen returns them
  Eigen::Matrix<double, N, N> vectors;  // column k: the unit eigenvector of values[k]
};

// The eigenvalues and eigenvectors of the symmetric matrix a (only its lower
// triangle is read): Eigen::SelfAdjointEigenSolver<Matrix<double, N, N>>(a).
// Instantiated for N = 2, 3, 4 only.
template <int N>
SymmetricEigen<N> symmetric_eigen(const Eigen::Matrix<double, N, N>& a);

}  // namespace opd
