#include "opd/metric_lloyd.h"
#include "opd/cell_quadrature.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/SparseCholesky>

#include "opd/symmetric_eigen.h"

namespace opd {
namespace {

template <int D>
using Matrix = Eigen::Matrix<double, D, D>;

// |H| at every site, each eigenvalue floored at 1e-4 of the sites' median
// largest (cells stay bounded where f is flat) and at kMaxAnisotropy of the
// site's own largest: cells at most 10:1, as the mean metric frame's default
// cap (an eigenvalue ratio of 1e4 near the axes of x^3 + y^3 made no better
// start and slower diagrams).
constexpr double kMaxAnisotropy = 1e-2;

template <int D>
std::vector<Matrix<D>> absolute_hessians(const Points<D>& sites, const ScalarField& f) {
  const int n = int(sites.cols());
  std::vector<double> xs(n), ys(n), zs(n), h(6 * std::size_t(n));
  for (int i = 0; i < n; ++i) {
    xs[i] = sites(0, i);
    ys[i] = sites(1, i);
    zs[i] = D == 3 ? sites(D - 1, i) : 0.0;
  }
  f.hessians(point_batch<D>(xs.data(), ys.data(), zs.data(), n), h.data());
  std::vector<SymmetricEigen<D>> eigen(n);
  std::vector<double> largest;
  for (int i = 0; i < n; ++i) {
    const Matrix<D> H = hessian_matrix<D>(&h[6 * std::size_t(i)]);
    eigen[i] = H.allFinite() ? symmetric_eigen<D>(H) : SymmetricEigen<D>{Vec<D>::Zero(), Matrix<D>::Identity()};
    eigen[i].values = eigen[i].values.cwiseAbs();
    if (eigen[i].values.maxCoeff() > 0) largest.push_back(eigen[i].values.maxCoeff());
  }
  double floor = 1;  // f flat at every site: Voronoi cells
  if (!largest.empty()) {
    std::nth_element(largest.begin(), largest.begin() + largest.size() / 2, largest.end());
    floor = 1e-4 * largest[largest.size() / 2];
  }
  std::vector<Matrix<D>> M(n);
  for (int i = 0; i < n; ++i) {
    const Vec<D>& l = eigen[i].values;
    M[i] = eigen[i].vectors * l.cwiseMax(std::max(floor, kMaxAnisotropy * l.maxCoeff())).asDiagonal() *
           eigen[i].vectors.transpose();
  }
  return M;
}

}  // namespace

template <int D>
void metric_power_diagram(const Points<D>& sites, const PowerDiagram<D>& neighbours, const ScalarField& f,
                          Points<D>& power_sites, Eigen::VectorXd& power_weights) {
  const int n = int(sites.cols());
  const std::vector<Matrix<D>> M = absolute_hessians<D>(sites, f);
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < neighbours.size(); ++i) {
    const CellView<D> cell = neighbours.cell(i);
    for (int k = 0; k < cell.facet_count; ++k) {
      const int j = cell.facet[k].neighbor;
      if (j >= 0 && j < n && j != i) edges.emplace_back(std::min(i, j), std::max(i, j));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  // Least squares over the edges, plus a weak pull (kPrior) towards the
  // quadratic with each site's own |H| about the mean site: it fixes the
  // gauge (a common affine function, which changes no cell) and any
  // component the edges leave unconnected. Weak next to the Laplacian's
  // smallest nonzero eigenvalue (~10 / n for n sites in the plane), so it
  // does not bend the integrated field even at n = 1e6.
  constexpr double kPrior = 1e-9;
  const Vec<D> mean = sites.rowwise().mean();
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(4 * edges.size() + n);
  for (int i = 0; i < n; ++i) entries.emplace_back(i, i, kPrior);
  for (const auto& [i, j] : edges) {
    entries.emplace_back(i, i, 1.0);
    entries.emplace_back(j, j, 1.0);
    entries.emplace_back(i, j, -1.0);
    entries.emplace_back(j, i, -1.0);
  }
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);

  // Gradients: (L + kPrior) G = kPrior G0 + sum over edges of the targets.
  Eigen::Matrix<double, Eigen::Dynamic, D> rhs(n, D);
  for (int i = 0; i < n; ++i) rhs.row(i) = kPrior * (M[i] * (sites.col(i) - mean)).transpose();
  for (const auto& [i, j] : edges) {
    const Vec<D> step = 0.5 * (M[i] + M[j]) * (sites.col(j) - sites.col(i));  // target of G_j - G_i
    rhs.row(j) += step.transpose();
    rhs.row(i) -= step.transpose();
  }
  const Eigen::Matrix<double, Eigen::Dynamic, D> G = solver.solve(rhs);
  // Values, from the gradients by the trapezoid rule along each edge.
  Eigen::VectorXd value_rhs(n);
  for (int i = 0; i < n; ++i) {
    const Vec<D> d = sites.col(i) - mean;
    value_rhs[i] = kPrior * 0.5 * d.dot(M[i] * d);
  }
  for (const auto& [i, j] : edges) {
    const double step = 0.5 * (G.row(i) + G.row(j)).dot((sites.col(j) - sites.col(i)).transpose());
    value_rhs[j] += step;
    value_rhs[i] -= step;
  }
  const Eigen::VectorXd F = solver.solve(value_rhs);

  // The upper envelope of the planes F_i + G_i . (x - x_i), as in ovt_power_diagram.
  power_sites.resize(D, n);
  power_weights.resize(n);
  for (int i = 0; i < n; ++i) {
    const Vec<D> g = G.row(i).transpose();
    power_sites.col(i) = 0.5 * g;
    power_weights[i] = 0.25 * g.squaredNorm() + F[i] - g.dot(sites.col(i));
  }
}

template <int D>
int metric_lloyd(Points<D>& sites, const Domain<D>& domain, const ScalarField& f, const LloydOptions& options,
                 Points<D>& power_sites, Eigen::VectorXd& power_weights) {
  // The surrogate is integrated along the sites' own Voronoi edges, not along
  // the previous metric diagram's: every site has them. (Along the metric
  // diagram's, the edges of a cell that emptied were lost, its site's planes
  // then came from the prior alone, and on Fig. 8 447 of 500 cells were empty
  // after 100 iterations, seed 2.)
  PowerDiagram<D> voronoi;
  const auto diagram_of = [&](const Points<D>& x, Points<D>& p, Eigen::VectorXd& w) {
    voronoi.compute(x, Eigen::VectorXd(), domain, DiagramOptions{options.threads});
    metric_power_diagram<D>(x, voronoi, f, p, w);
  };
  const int iterations = lloyd<D>(sites, domain, options, diagram_of);
  diagram_of(sites, power_sites, power_weights);
  return iterations;
}

template void metric_power_diagram<2>(const Points<2>&, const PowerDiagram<2>&, const ScalarField&, Points<2>&,
                                      Eigen::VectorXd&);
template void metric_power_diagram<3>(const Points<3>&, const PowerDiagram<3>&, const ScalarField&, Points<3>&,
                                      Eigen::VectorXd&);
template int metric_lloyd<2>(Points<2>&, const Domain<2>&, const ScalarField&, const LloydOptions&, Points<2>&,
                             Eigen::VectorXd&);
template int metric_lloyd<3>(Points<3>&, const Domain<3>&, const ScalarField&, const LloydOptions&, Points<3>&,
                             Eigen::VectorXd&);

}  // namespace opd
