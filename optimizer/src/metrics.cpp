#include "opd/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "opd/cell_quadrature.h"
#include "opd/scalar_field.h"
#include "opd/symmetric_eigen.h"

namespace opd {
namespace {

template <int D>
using Matrix = Eigen::Matrix<double, D, D>;

template <int D>
Vec<D> point_of(const QuadraturePoints& q, int k) {
  Vec<D> x;
  x[0] = q.x[k];
  x[1] = q.y[k];
  if constexpr (D == 3) x[2] = q.z[k];
  return x;
}

void push(QuadraturePoints& q, const double* p, int d) { q.push(p[0], p[1], d == 3 ? p[2] : 0.0, 0); }

}  // namespace

template <int D>
CellMetrics cell_metrics(const PowerDiagram<D>& diagram, const ScalarField& f, const ScalarField* rho,
                         int quadrature_degree) {
  const int n = diagram.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CellMetrics m{std::vector<double>(n, nan), std::vector<double>(n, nan), std::vector<double>(n, nan)};
  const SimplexRule& rule = simplex_rule<D>(quadrature_degree);
  constexpr int kEntries = D * (D + 1) / 2;  // distinct entries of a symmetric D x D matrix
  constexpr int kRow = kEntries + D;
  QuadraturePoints q, corners;
  std::vector<double> h, r, hc, rows;
  for (int i = 0; i < n; ++i) {
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty || !(cell.measure > 0)) continue;
    q.clear();
    append_cell_points<D>(cell, rule, q);
    h.resize(6 * q.size());
    r.assign(q.size(), 1.0);
    f.hessians(point_batch<D>(q), h.data());
    if (rho) rho->values(point_batch<D>(q), r.data());
    Matrix<D> mean = Matrix<D>::Zero();
    double rho_mean = 0;
    for (int k = 0; k < q.size(); ++k) {
      mean += q.weight[k] * hessian_matrix<D>(&h[6 * k]);
      rho_mean += q.weight[k] * r[k];
    }
    mean /= cell.measure;
    rho_mean /= cell.measure;
    const SymmetricEigen<D> eigen = symmetric_eigen<D>(mean);
    const Vec<D> values = eigen.values.cwiseAbs();
    const double det = values.prod();
    // Vertices (and the centroid) for the max-over-pairs measures, one flat row each:
    // H's distinct entries, off-diagonals times sqrt 2, so that row distances are
    // Frobenius norms; then the point mapped by R^T, R R^T = |Hbar|, so that squared
    // distances are (x-y)^T |Hbar| (x-y). A restricted cell lists the vertices of all
    // its pieces (hundreds for a few sites on a fine mesh): the pair loop is then the
    // whole cost, and it does nothing else.
    corners.clear();
    for (int v = 0; v < cell.vertex_count; ++v) push(corners, cell.vertex[v].data(), D);
    push(corners, cell.centroid.data(), D);
    hc.resize(6 * corners.size());
    f.hessians(point_batch<D>(corners), hc.data());
    const Matrix<D> root = eigen.vectors * values.cwiseSqrt().asDiagonal();
    rows.resize(std::size_t(kRow) * corners.size());
    for (int a = 0; a < corners.size(); ++a) {
      double* row = &rows[std::size_t(kRow) * a];
      const double* h_a = &hc[6 * a];
      for (int j = 0; j < D; ++j) row[j] = h_a[j];
      for (int j = D; j < kEntries; ++j) row[j] = std::sqrt(2.0) * h_a[j + 3 - D];
      const Vec<D> mapped = root.transpose() * point_of<D>(corners, a);
      for (int j = 0; j < D; ++j) row[kEntries + j] = mapped[j];
    }
    double variation2 = 0, diameter2 = 0;
    for (int a = 0; a < corners.size(); ++a) {
      const double* row_a = &rows[std::size_t(kRow) * a];
      for (int b = a + 1; b < corners.size(); ++b) {
        const double* row_b = &rows[std::size_t(kRow) * b];
        double h2 = 0, x2 = 0;
        for (int j = 0; j < kEntries; ++j) h2 += (row_a[j] - row_b[j]) * (row_a[j] - row_b[j]);
        for (int j = kEntries; j < kRow; ++j) x2 += (row_a[j] - row_b[j]) * (row_a[j] - row_b[j]);
        variation2 = std::max(variation2, h2);
        diameter2 = std::max(diameter2, x2);
      }
    }
    const double variation = std::sqrt(variation2);
    m.hessian_variation[i] = variation;
    m.shape_ratio[i] = det > 0 ? std::sqrt(diameter2) / std::pow(cell.measure * std::sqrt(det), 1.0 / D) : nan;
    m.modified_area[i] = std::pow(std::pow(rho_mean, D) * det, 1.0 / (D + 2)) * cell.measure;
  }
  return m;
}

Summary summarize(const std::vector<double>& values, int bins) {
  Summary s;
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  s.histogram.assign(std::max(bins, 1), 0);
  if (v.empty()) return s;
  s.count = int(v.size());
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  double sum = 0, sum2 = 0;
  for (double x : v) sum += x;
  s.mean = sum / s.count;
  for (double x : v) sum2 += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(sum2 / s.count);
  s.lo = s.min;
  s.hi = s.max;
  const double width = (s.hi - s.lo) / s.histogram.size();
  for (double x : v) {
    int b = width > 0 ? int((x - s.lo) / width) : 0;
    s.histogram[std::min(b, int(s.histogram.size()) - 1)]++;
  }
  return s;
}

namespace {

template <int D, class Approximant>
ApproximationErrors errors(const PowerDiagram<D>& diagram, const ScalarField& f, const ScalarField* rho,
                           int quadrature_degree, Approximant approximant) {
  const SimplexRule& rule = simplex_rule<D>(quadrature_degree);
  QuadraturePoints q;
  std::vector<double> fv, r;
  ApproximationErrors e;
  double l2 = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    q.clear();
    append_cell_points<D>(diagram.cell(i), rule, q);
    fv.resize(q.size());
    r.assign(q.size(), 1.0);
    f.values(point_batch<D>(q), fv.data());
    if (rho) rho->values(point_batch<D>(q), r.data());
    for (int k = 0; k < q.size(); ++k) {
      const double d = fv[k] - approximant(i, point_of<D>(q, k));
      e.l1 += q.weight[k] * r[k] * std::abs(d);
      l2 += q.weight[k] * r[k] * d * d;
    }
  }
  e.l2 = std::sqrt(l2);
  return e;
}

}  // namespace

template <int D>
ApproximationErrors opd_errors(const PowerDiagram<D>& diagram, const std::vector<LinearFit<D>>& fits,
                               const ScalarField& f, const ScalarField* rho, int quadrature_degree) {
  return errors<D>(diagram, f, rho, quadrature_degree, [&](int i, const Vec<D>& x) { return fits[i](x); });
}

template <int D>
ApproximationErrors ovt_errors(const PowerDiagram<D>& diagram, const Points<D>& generators, const ScalarField& f,
                               const ScalarField* rho, int quadrature_degree) {
  const int n = int(generators.cols());
  std::vector<double> x(n), y(n), z(n), value(n), gradient(3 * n);
  for (int i = 0; i < n; ++i) {
    x[i] = generators(0, i);
    y[i] = generators(1, i);
    z[i] = D == 3 ? generators(D - 1, i) : 0.0;
  }
  const PointBatch batch = point_batch<D>(x.data(), y.data(), z.data(), n);
  f.values(batch, value.data());
  f.gradients(batch, gradient.data());
  return errors<D>(diagram, f, rho, quadrature_degree, [&](int i, const Vec<D>& p) {
    double t = value[i];
    for (int a = 0; a < D; ++a) t += gradient[3 * i + a] * (p[a] - generators(a, i));
    return t;
  });
}

template CellMetrics cell_metrics<2>(const PowerDiagram<2>&, const ScalarField&, const ScalarField*, int);
template CellMetrics cell_metrics<3>(const PowerDiagram<3>&, const ScalarField&, const ScalarField*, int);
template ApproximationErrors opd_errors<2>(const PowerDiagram<2>&, const std::vector<LinearFit<2>>&,
                                           const ScalarField&, const ScalarField*, int);
template ApproximationErrors opd_errors<3>(const PowerDiagram<3>&, const std::vector<LinearFit<3>>&,
                                           const ScalarField&, const ScalarField*, int);
template ApproximationErrors ovt_errors<2>(const PowerDiagram<2>&, const Points<2>&, const ScalarField&,
                                           const ScalarField*, int);
template ApproximationErrors ovt_errors<3>(const PowerDiagram<3>&, const Points<3>&, const ScalarField&,
                                           const ScalarField*, int);

}  // namespace opd
