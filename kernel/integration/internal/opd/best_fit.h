// Fitting P_i* from quadrature samples: the normal equations, accumulated in
// one vectorized pass, and the squared error of a fit over the same samples.
#pragma once

#include <Eigen/Core>

#include "opd/geometry.h"
#include "opd/linear_fit.h"
#include "opd/simd.h"

namespace opd {

// 3D sums over samples k < count, in eight partial sums combined in a fixed
// order (src/sample_sums.cpp): the same bits on every CPU, run in SSE2, AVX2
// or AVX-512 copies. fit_sums3 writes the 14 sums BestFitPlane<3>::add
// accumulates, in the order 1, u, v, t, uu, vu, vv, tu, tv, tt, f, uf, vf, tf
// (u = (x - cx) s, ...); squared_error_sum3 returns sum weight (f - P)^2 for
// P = value + g . (x - c).
void fit_sums3(const double* x, const double* y, const double* z, const double* weight, const double* f, int count,
               double cx, double cy, double cz, double s, double* sums);
double squared_error_sum3(const double* x, const double* y, const double* z, const double* weight, const double* f,
                          int count, double cx, double cy, double cz, double value, double gx, double gy, double gz);

// sum_k weight[k] (f[k] - P(x_k))^2 over samples given as arrays (z is
// ignored in 2D; a density is part of the weights).
template <int D>
double squared_error(const LinearFit<D>& P, const double* x, const double* y, const double* z, const double* weight,
                     const double* f, int count);

// Accumulates the normal equations of min_P sum_q w_q (f_q - P(x_q))^2 in
// coordinates u = (x - center) / scale, which keeps them well conditioned
// whatever the cell's size and position (center: the cell's centroid, scale:
// its diameter or measure^(1/D)).
template <int D>
class BestFitPlane {
 public:
  BestFitPlane(const Vec<D>& center, double scale);
  // Adds the samples k < count, given as arrays (z is ignored in 2D; a
  // density is part of the weights). One vectorized pass: a point-by-point
  // update ran one dependency chain per coefficient, 20% of a 3D evaluation.
  void add(const double* x, const double* y, const double* z, const double* weight, const double* f,
           int count);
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

template <int D>
inline void BestFitPlane<D>::add(const double* x, const double* y, const double* z, const double* weight,
                                 const double* f, int count) {
  const double cx = center_[0], cy = center_[1], s = inverse_scale_;
  if constexpr (D == 2) {
    (void)z;
    double s1 = 0, su = 0, sv = 0, suu = 0, svu = 0, svv = 0, sf = 0, suf = 0, svf = 0;
    OPD_SIMD(reduction(+ : s1, su, sv, suu, svu, svv, sf, suf, svf))
    for (int k = 0; k < count; ++k) {
      const double w = weight[k], u = (x[k] - cx) * s, v = (y[k] - cy) * s;
      const double wu = w * u, wv = w * v;
      s1 += w;
      su += wu;
      sv += wv;
      suu += wu * u;
      svu += wv * u;
      svv += wv * v;
      sf += w * f[k];
      suf += wu * f[k];
      svf += wv * f[k];
    }
    normal_(0, 0) += s1;
    normal_(1, 0) += su;
    normal_(2, 0) += sv;
    normal_(1, 1) += suu;
    normal_(2, 1) += svu;
    normal_(2, 2) += svv;
    rhs_[0] += sf;
    rhs_[1] += suf;
    rhs_[2] += svf;
  } else {
    double m[14];
    fit_sums3(x, y, z, weight, f, count, cx, cy, center_[2], s, m);
    normal_(0, 0) += m[0];
    normal_(1, 0) += m[1];
    normal_(2, 0) += m[2];
    normal_(3, 0) += m[3];
    normal_(1, 1) += m[4];
    normal_(2, 1) += m[5];
    normal_(2, 2) += m[6];
    normal_(3, 1) += m[7];
    normal_(3, 2) += m[8];
    normal_(3, 3) += m[9];
    rhs_[0] += m[10];
    rhs_[1] += m[11];
    rhs_[2] += m[12];
    rhs_[3] += m[13];
  }
}

template <int D>
inline double squared_error(const LinearFit<D>& P, const double* x, const double* y, const double* z,
                            const double* weight, const double* f, int count) {
  const double cx = P.center[0], cy = P.center[1], gx = P.slope[0], gy = P.slope[1], value = P.value;
  double sum = 0;
  if constexpr (D == 2) {
    (void)z;
    OPD_SIMD(reduction(+ : sum))
    for (int k = 0; k < count; ++k) {
      const double r = f[k] - (value + (gx * (x[k] - cx) + gy * (y[k] - cy)));
      sum += weight[k] * r * r;
    }
  } else {
    sum = squared_error_sum3(x, y, z, weight, f, count, cx, cy, P.center[2], value, gx, gy, P.slope[2]);
  }
  return sum;
}

}  // namespace opd
