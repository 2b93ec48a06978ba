#include "opd/metric_frame.h"

#include <cmath>
#include <vector>

#include "opd/cell_quadrature.h"
#include "opd/scalar_field.h"
#include "opd/power_diagram.h"
#include "opd/symmetric_eigen.h"

namespace opd {
namespace {

template <int D>
using Matrix = Eigen::Matrix<double, D, D>;

template <int D>
void pack_hessian(const Matrix<D>& H, double* h) {
  h[0] = H(0, 0);
  h[1] = H(1, 1);
  h[3] = H(0, 1);
  if constexpr (D == 2) {
    h[2] = h[4] = h[5] = 0;
  } else {
    h[2] = H(2, 2);
    h[4] = H(0, 2);
    h[5] = H(1, 2);
  }
}

}  // namespace

template <int D>
MetricFrame<D> mean_metric_frame(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                 double max_stretch) {
  // A regular lattice of sample cells over the domain's box: symmetric
  // problems give symmetric samples, hence exactly round frames.
  const int k = D == 2 ? 24 : 10;
  const Box<D>& box = domain.bounding_box();
  Points<D> lattice(D, int(std::pow(k, D)));
  for (int i = 0; i < lattice.cols(); ++i)
    for (int a = 0, rest = i; a < D; ++a, rest /= k)
      lattice(a, i) = box.lo[a] + (rest % k + 0.5) / k * (box.hi[a] - box.lo[a]);
  PowerDiagram<D> diagram;
  diagram.compute(lattice, Eigen::VectorXd(), domain);
  QuadraturePoints q;
  const SimplexRule& rule = simplex_rule<D>(2);
  for (int i = 0; i < diagram.size(); ++i) append_cell_points<D>(diagram.cell(i), rule, q);
  const PointBatch batch = point_batch<D>(q);
  std::vector<double> hessian(6 * q.size()), density(q.size(), 1.0);
  f.hessians(batch, hessian.data());
  if (rho) rho->values(batch, density.data());

  Matrix<D> mean_log = Matrix<D>::Zero();
  double total = 0;
  for (int s = 0; s < q.size(); ++s) {
    const Matrix<D> H = hessian_matrix<D>(&hessian[6 * s]);
    if (!H.allFinite() || !(density[s] >= 0) || !std::isfinite(density[s])) continue;
    const SymmetricEigen<D> eigen = symmetric_eigen<D>(H);
    Eigen::Matrix<double, D, 1> lambda = eigen.values.cwiseAbs();
    const double largest = lambda.maxCoeff();
    if (!(largest > 0)) continue;  // no curvature here: no preferred shape
    lambda = lambda.cwiseMax(1e-12 * largest);
    const double weight = q.weight[s] * std::pow(density[s], D / 4.0) * std::sqrt(lambda.prod());
    Eigen::Matrix<double, D, 1> log_shape = lambda.array().log().matrix();
    log_shape.array() -= log_shape.mean();  // unit determinant
    mean_log += weight * eigen.vectors * log_shape.asDiagonal() * eigen.vectors.transpose();
    total += weight;
  }
  MetricFrame<D> frame;
  if (!(total > 0) || !std::isfinite(total)) return frame;
  mean_log /= total;
  const SymmetricEigen<D> eigen = symmetric_eigen<D>(mean_log);
  Eigen::Matrix<double, D, 1> l = eigen.values;
  // The cell is round in the metric exp(L): its axes go as exp(-l / 2).
  const double half_range = 0.5 * (l.maxCoeff() - l.minCoeff()), cap = std::log(max_stretch);
  if (half_range > cap) l *= cap / half_range;
  frame.stretch = std::exp(std::min(half_range, cap));
  frame.B = eigen.vectors * (-0.5 * l.array()).exp().matrix().asDiagonal() * eigen.vectors.transpose();
  return frame;
}

template <int D>
Domain<D> domain_in_frame(const Domain<D>& domain, const MetricFrame<D>& frame) {
  return linear_image<D>(domain, frame.B.inverse());
}

template <int D>
void diagram_from_frame(const MetricFrame<D>& frame, Points<D>& sites, Eigen::VectorXd& weights) {
  // y-space power: |y|^2 - 2 q.y + c with c = |q|^2 - w; with y = B^-1 x the
  // ordering is that of -2 (B^-T q).x + c.
  const Matrix<D> inverse_transpose = frame.B.inverse().transpose();
  if (weights.size() != sites.cols()) weights = Eigen::VectorXd::Zero(sites.cols());
  for (int i = 0; i < sites.cols(); ++i) {
    const double c = sites.col(i).squaredNorm() - weights[i];
    sites.col(i) = inverse_transpose * sites.col(i);
    weights[i] = sites.col(i).squaredNorm() - c;
  }
}

template <int D>
void diagram_to_frame(const MetricFrame<D>& frame, Points<D>& sites, Eigen::VectorXd& weights) {
  // x-space power |x|^2 - 2 p.x + c with x = B y: -2 (B^T p).y + c orders the
  // cells as |y|^2 - 2 q.y + c does.
  const Matrix<D> transpose = frame.B.transpose();
  if (weights.size() != sites.cols()) weights = Eigen::VectorXd::Zero(sites.cols());
  for (int i = 0; i < sites.cols(); ++i) {
    const double c = sites.col(i).squaredNorm() - weights[i];
    sites.col(i) = transpose * sites.col(i);
    weights[i] = sites.col(i).squaredNorm() - c;
  }
}

template <int D>
PointBatch FieldInFrame<D>::to_x(const PointBatch& batch) const {
  thread_local std::vector<double> buffer;
  const int n = batch.size;
  if (buffer.size() < 3 * std::size_t(n)) buffer.resize(3 * std::size_t(n));  // grow only: no zero-fill per call
  double* __restrict x = buffer.data();
  double* __restrict y = x + n;
  const double* __restrict bx = batch.x;
  const double* __restrict by = batch.y;
  // Scalar entries and one loop per output coordinate: the loops vectorize
  // (a Vec<D> per point did not, and cost 4x evaluating f itself on Fig. 15).
  const Matrix<D>& B = frame_.B;
  if constexpr (D == 2) {
    const double b00 = B(0, 0), b01 = B(0, 1), b10 = B(1, 0), b11 = B(1, 1);
    for (int k = 0; k < n; ++k) x[k] = b00 * bx[k] + b01 * by[k];
    for (int k = 0; k < n; ++k) y[k] = b10 * bx[k] + b11 * by[k];
    return PointBatch{x, y, nullptr, n};
  } else {
    double* __restrict z = y + n;
    if (!batch.z) {  // a 2D batch: the plane z = 0
      for (int k = 0; k < n; ++k) x[k] = B(0, 0) * bx[k] + B(0, 1) * by[k];
      for (int k = 0; k < n; ++k) y[k] = B(1, 0) * bx[k] + B(1, 1) * by[k];
      for (int k = 0; k < n; ++k) z[k] = B(2, 0) * bx[k] + B(2, 1) * by[k];
      return PointBatch{x, y, z, n};
    }
    const double* __restrict bz = batch.z;
    const double b00 = B(0, 0), b01 = B(0, 1), b02 = B(0, 2), b10 = B(1, 0), b11 = B(1, 1),
                 b12 = B(1, 2), b20 = B(2, 0), b21 = B(2, 1), b22 = B(2, 2);
    for (int k = 0; k < n; ++k) x[k] = b00 * bx[k] + b01 * by[k] + b02 * bz[k];
    for (int k = 0; k < n; ++k) y[k] = b10 * bx[k] + b11 * by[k] + b12 * bz[k];
    for (int k = 0; k < n; ++k) z[k] = b20 * bx[k] + b21 * by[k] + b22 * bz[k];
    return PointBatch{x, y, z, n};
  }
}

template <int D>
void FieldInFrame<D>::values(const PointBatch& batch, double* out) const {
  field_.values(to_x(batch), out);
}

template <int D>
const ScalarField* FieldInFrame<D>::linear_preimage(Eigen::Matrix3d& map) const {
  map.setIdentity();
  map.template topLeftCorner<D, D>() = frame_.B;
  return &field_;
}

template <int D>
void FieldInFrame<D>::gradients(const PointBatch& batch, double* out) const {
  field_.gradients(to_x(batch), out);
  for (int k = 0; k < batch.size; ++k) {
    const Vec<D> g = frame_.B.transpose() * Eigen::Map<const Vec<D>>(out + 3 * k);
    for (int a = 0; a < D; ++a) out[3 * k + a] = g[a];
  }
}

template <int D>
void FieldInFrame<D>::hessians(const PointBatch& batch, double* out) const {
  field_.hessians(to_x(batch), out);
  for (int k = 0; k < batch.size; ++k)
    pack_hessian<D>(frame_.B.transpose() * hessian_matrix<D>(out + 6 * k) * frame_.B, out + 6 * k);
}

template MetricFrame<2> mean_metric_frame<2>(const Domain<2>&, const ScalarField&, const ScalarField*, double);
template MetricFrame<3> mean_metric_frame<3>(const Domain<3>&, const ScalarField&, const ScalarField*, double);
template Domain<2> domain_in_frame<2>(const Domain<2>&, const MetricFrame<2>&);
template Domain<3> domain_in_frame<3>(const Domain<3>&, const MetricFrame<3>&);
template void diagram_from_frame<2>(const MetricFrame<2>&, Points<2>&, Eigen::VectorXd&);
template void diagram_from_frame<3>(const MetricFrame<3>&, Points<3>&, Eigen::VectorXd&);
template void diagram_to_frame<2>(const MetricFrame<2>&, Points<2>&, Eigen::VectorXd&);
template void diagram_to_frame<3>(const MetricFrame<3>&, Points<3>&, Eigen::VectorXd&);
template class FieldInFrame<2>;
template class FieldInFrame<3>;

}  // namespace opd
