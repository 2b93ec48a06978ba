#include "opd/ovt.h"

#include <algorithm>
#include <cmath>

#include "opd/cell_quadrature.h"
#include "opd/scalar_field.h"
#include "opd/symmetric_eigen.h"

namespace opd {
namespace {

template <int D>
void gradients_at(const Points<D>& x, const ScalarField& f, Eigen::VectorXd& value, Points<D>& gradient) {
  const int n = int(x.cols());
  std::vector<double> xs(n), ys(n), zs(n), g(3 * n);
  for (int i = 0; i < n; ++i) {
    xs[i] = x(0, i);
    ys[i] = x(1, i);
    zs[i] = D == 3 ? x(D - 1, i) : 0.0;
  }
  const PointBatch batch = point_batch<D>(xs.data(), ys.data(), zs.data(), n);
  value.resize(n);
  f.values(batch, value.data());
  f.gradients(batch, g.data());
  gradient.resize(D, n);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) gradient(a, i) = g[3 * i + a];
}

}  // namespace

template <int D>
void ovt_power_diagram(const Points<D>& sites, const ScalarField& f, Points<D>& power_sites,
                       Eigen::VectorXd& power_weights) {
  Eigen::VectorXd value;
  Points<D> gradient;
  gradients_at<D>(sites, f, value, gradient);
  const int n = int(sites.cols());
  power_sites = 0.5 * gradient;
  power_weights.resize(n);
  for (int i = 0; i < n; ++i)
    power_weights[i] = 0.25 * gradient.col(i).squaredNorm() + value[i] - gradient.col(i).dot(sites.col(i));
}

template <int D>
double ovt_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                  int quadrature_degree) {
  Eigen::VectorXd value;
  Points<D> gradient;
  gradients_at<D>(sites, f, value, gradient);
  const SimplexRule& rule = simplex_rule<D>(quadrature_degree);
  QuadraturePoints q;
  std::vector<double> fv;
  double total = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    q.clear();
    append_cell_points<D>(diagram.cell(i), rule, q);
    fv.resize(q.size());
    f.values(point_batch<D>(q), fv.data());
    for (int k = 0; k < q.size(); ++k) {
      Vec<D> x;
      x[0] = q.x[k];
      x[1] = q.y[k];
      if constexpr (D == 3) x[2] = q.z[k];
      total += q.weight[k] * (fv[k] - value[i] - gradient.col(i).dot(x - sites.col(i)));
    }
  }
  return total;
}

template <int D>
int lloyd(Points<D>& sites, const Domain<D>& domain, const LloydOptions& options,
          const DiagramOfSites<D>& diagram_of) {
  PowerDiagram<D> diagram;
  Points<D> p;
  Eigen::VectorXd w;
  const double size = (domain.bounding_box().hi - domain.bounding_box().lo).maxCoeff();
  int iteration = 0;
  while (iteration < options.iterations) {
    if (options.proceed && !options.proceed()) break;
    ++iteration;
    diagram_of(sites, p, w);
    // The same diagram with its sites next to their cells: the neighbour
    // search, which starts from each site, then finds them fast.
    align_power_diagram<D>(p, w, sites);
    diagram.compute(p, w, domain, DiagramOptions{options.threads});
    double moved = 0;
    for (int i = 0; i < sites.cols(); ++i) {
      const CellView<D> cell = diagram.cell(i);
      if (cell.empty) continue;  // keeps its position; its plane is nowhere on top
      moved = std::max(moved, (cell.centroid - sites.col(i)).cwiseAbs().maxCoeff());
      sites.col(i) = cell.centroid;
    }
    if (moved <= options.tolerance * size) break;
  }
  return iteration;
}

template <int D>
int ovt_lloyd(Points<D>& sites, const Domain<D>& domain, const ScalarField& f, const LloydOptions& options) {
  return lloyd<D>(sites, domain, options, [&f](const Points<D>& x, Points<D>& p, Eigen::VectorXd& w) {
    ovt_power_diagram<D>(x, f, p, w);
  });
}

namespace {

// power_i(x) = |x - p_i|^2 - w_i = |x|^2 - 2 x.p_i + c_i with c_i = |p_i|^2 - w_i.
// lambda * (-2 x.p_i + c_i) - 2 x.t is the same ordering with p'_i = lambda p_i + t
// and c'_i = lambda c_i, so w'_i = |p'_i|^2 - lambda c_i.
template <int D>
void change_gauge(Points<D>& sites, Eigen::VectorXd& weights, double lambda, const Vec<D>& t) {
  for (int i = 0; i < sites.cols(); ++i) {
    const double c = sites.col(i).squaredNorm() - weights[i];
    sites.col(i) = lambda * sites.col(i) + t;
    weights[i] = sites.col(i).squaredNorm() - lambda * c;
  }
}

}  // namespace

template <int D>
void fit_power_diagram_in_box(Points<D>& sites, Eigen::VectorXd& weights, const Box<D>& box) {
  const int n = int(sites.cols());
  if (n == 0) return;
  if (weights.size() != n) weights = Eigen::VectorXd::Zero(n);
  const Vec<D> lo = sites.rowwise().minCoeff(), hi = sites.rowwise().maxCoeff();
  const Vec<D> extent = (hi - lo).cwiseMax(1e-300), room = 0.98 * (box.hi - box.lo);
  const double lambda = std::min(1.0, (room.array() / extent.array()).minCoeff());
  const Vec<D> from = 0.5 * (lo + hi), to = 0.5 * (box.lo + box.hi);
  change_gauge<D>(sites, weights, lambda, to - lambda * from);
}

template <int D>
void align_power_diagram(Points<D>& sites, Eigen::VectorXd& weights, const Points<D>& targets) {
  const int n = int(sites.cols());
  if (n < 2 || targets.cols() != n) return;
  if (weights.size() != n) weights = Eigen::VectorXd::Zero(n);
  const Vec<D> p_mean = sites.rowwise().mean(), q_mean = targets.rowwise().mean();
  double covariance = 0, variance = 0;
  for (int i = 0; i < n; ++i) {
    covariance += (sites.col(i) - p_mean).dot(targets.col(i) - q_mean);
    variance += (sites.col(i) - p_mean).squaredNorm();
  }
  const double lambda = covariance / variance;
  if (!(lambda > 0) || !std::isfinite(lambda)) return;  // no gauge brings them nearer
  change_gauge<D>(sites, weights, lambda, q_mean - lambda * p_mean);
}

template <int D>
double mean_site_offset(const Points<D>& sites, const Points<D>& targets, const Domain<D>& domain) {
  const int n = int(sites.cols());
  if (n == 0) return 0;
  const double spacing = std::pow(domain.measure() / n, 1.0 / D);
  return (sites - targets).colwise().norm().sum() / (n * spacing);
}

template <int D>
bool is_convex_on(const PowerDiagram<D>& diagram, const ScalarField& f, double tolerance) {
  const SimplexRule& rule = simplex_rule<D>(2);
  QuadraturePoints q;
  for (int i = 0; i < diagram.size(); ++i) append_cell_points<D>(diagram.cell(i), rule, q);
  std::vector<double> h(6 * q.size());
  f.hessians(point_batch<D>(q), h.data());
  for (int k = 0; k < q.size(); ++k) {
    const Eigen::Matrix<double, D, D> H = hessian_matrix<D>(&h[6 * k]);
    const Vec<D> values = symmetric_eigen<D>(H).values;
    if (values[0] < -tolerance * values.cwiseAbs().maxCoeff()) return false;
  }
  return true;
}

template void ovt_power_diagram<2>(const Points<2>&, const ScalarField&, Points<2>&, Eigen::VectorXd&);
template void ovt_power_diagram<3>(const Points<3>&, const ScalarField&, Points<3>&, Eigen::VectorXd&);
template double ovt_energy<2>(const PowerDiagram<2>&, const Points<2>&, const ScalarField&, int);
template double ovt_energy<3>(const PowerDiagram<3>&, const Points<3>&, const ScalarField&, int);
template int lloyd<2>(Points<2>&, const Domain<2>&, const LloydOptions&, const DiagramOfSites<2>&);
template int lloyd<3>(Points<3>&, const Domain<3>&, const LloydOptions&, const DiagramOfSites<3>&);
template int ovt_lloyd<2>(Points<2>&, const Domain<2>&, const ScalarField&, const LloydOptions&);
template int ovt_lloyd<3>(Points<3>&, const Domain<3>&, const ScalarField&, const LloydOptions&);
template void fit_power_diagram_in_box<2>(Points<2>&, Eigen::VectorXd&, const Box<2>&);
template void fit_power_diagram_in_box<3>(Points<3>&, Eigen::VectorXd&, const Box<3>&);
template void align_power_diagram<2>(Points<2>&, Eigen::VectorXd&, const Points<2>&);
template void align_power_diagram<3>(Points<3>&, Eigen::VectorXd&, const Points<3>&);
template double mean_site_offset<2>(const Points<2>&, const Points<2>&, const Domain<2>&);
template double mean_site_offset<3>(const Points<3>&, const Points<3>&, const Domain<3>&);
template bool is_convex_on<2>(const PowerDiagram<2>&, const ScalarField&, double);
template bool is_convex_on<3>(const PowerDiagram<3>&, const ScalarField&, double);

}  // namespace opd
