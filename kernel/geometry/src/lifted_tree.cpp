#include "opd/lifted_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace opd {
namespace {
// Sites per leaf: a leaf's sites are tested two at a time against the cell's
// vertices (may_cut), a node costs one bound per vertex; docs/kernel.md has
// the measurements behind the size.
constexpr int kLeafSize = 64;
}  // namespace

template <int D>
void LiftedTree<D>::build(const Vec<D>* points, const double* weight, const std::uint8_t* hidden, int n) {
  node_.clear();
  id_.clear();
  for (int k = 0; k < n; ++k)
    if (!hidden[k]) id_.push_back(k);
  if (id_.empty()) return;
  node_.reserve(4 * (id_.size() / kLeafSize + 1));
  node_.emplace_back();
  build_node(0, 0, int(id_.size()), points, weight);
  const std::size_t m = id_.size();
  for (int a = 0; a < D; ++a) coordinate_[a].resize(m);
  weight_.resize(m);
  for (std::size_t e = 0; e < m; ++e) {
    for (int a = 0; a < D; ++a) coordinate_[a][e] = points[id_[e]][a];
    weight_[e] = weight[id_[e]];
  }
}

// Fills node `at` (already allocated) with the entries [begin, end), then its children.
template <int D>
void LiftedTree<D>::build_node(int at, int begin, int end, const Vec<D>* point, const double* weight) {
  Vec<D> lo = point[id_[begin]], hi = lo;
  for (int e = begin + 1; e < end; ++e) {
    lo = lo.cwiseMin(point[id_[e]]);
    hi = hi.cwiseMax(point[id_[e]]);
  }
  const Vec<D> origin = 0.5 * (lo + hi);
  // Least-squares slope of gamma = |u|^2 - w on u (any slope gives a valid
  // bound; this one a tight one where the lifted points are nearly planar).
  const int m = end - begin;
  Vec<D> mean_u = Vec<D>::Zero();
  double mean_g = 0;
  for (int e = begin; e < end; ++e) {
    const Vec<D> u = point[id_[e]] - origin;
    mean_u += u;
    mean_g += u.squaredNorm() - weight[id_[e]];
  }
  mean_u /= m;
  mean_g /= m;
  Eigen::Matrix<double, D, D> cov = Eigen::Matrix<double, D, D>::Zero();
  Vec<D> rhs = Vec<D>::Zero();
  for (int e = begin; e < end; ++e) {
    const Vec<D> u = point[id_[e]] - origin;
    const Vec<D> du = u - mean_u;
    cov += du * du.transpose();
    rhs += (u.squaredNorm() - weight[id_[e]] - mean_g) * du;
  }
  Vec<D> slope = Vec<D>::Zero();
  const double trace = cov.trace();
  if (m > D && trace > 0 && cov.determinant() > 1e-9 * std::pow(trace / D, D)) {
    slope = cov.ldlt().solve(rhs);
    if (!slope.allFinite()) slope.setZero();
  }
  double floor = std::numeric_limits<double>::infinity(), magnitude = 0;
  for (int e = begin; e < end; ++e) {
    const Vec<D> u = point[id_[e]] - origin;
    const double u2 = u.squaredNorm(), su = slope.dot(u);
    floor = std::min(floor, u2 - weight[id_[e]] - su);
    magnitude = std::max(magnitude, u2 + std::abs(weight[id_[e]]) + std::abs(su));
  }
  {
    Node& node = node_[at];
    node.origin = origin;
    node.half = (lo - origin).cwiseAbs().cwiseMax((hi - origin).cwiseAbs());
    node.slope = slope;
    node.floor = floor - 1e-12 * magnitude;  // the rounding of gamma_j - slope.u_j
    node.begin = begin;
    node.end = end;
    node.child = -1;
  }
  if (m <= kLeafSize) return;
  // Split where the bound is loosest. Its slack is the lifted points' bend
  // away from the fitted plane, about kappa_a (extent_a / 2)^2 along axis a
  // with kappa_a the curvature of gamma along it: 1 for unweighted sites (the
  // longest axis), but 100 along y for generators squashed 100 times in y,
  // whose boxes must then be 10 times thinner in y than in x.
  Vec<D> curvature = Vec<D>::Ones();
  if (m > 2 * D + 1) {
    Vec<D> mean_s = Vec<D>::Zero();
    for (int e = begin; e < end; ++e) mean_s += (point[id_[e]] - origin - mean_u).cwiseAbs2();
    mean_s /= m;
    Vec<D> num = Vec<D>::Zero(), den = Vec<D>::Zero();
    for (int e = begin; e < end; ++e) {
      const Vec<D> u = point[id_[e]] - origin;
      const double residual = u.squaredNorm() - weight[id_[e]] - mean_g - slope.dot(u - mean_u);
      const Vec<D> ds = (u - mean_u).cwiseAbs2() - mean_s;
      num += residual * ds;
      den += ds.cwiseAbs2();
    }
    for (int a = 0; a < D; ++a)
      if (den[a] > 0 && std::isfinite(num[a] / den[a])) curvature[a] = std::max(num[a] / den[a], 0.0);
    if (!(curvature.maxCoeff() > 0)) curvature.setOnes();
  }
  int axis = 0;
  double worst = -1;
  for (int a = 0; a < D; ++a) {
    const double slack = curvature[a] * (hi[a] - lo[a]) * (hi[a] - lo[a]);
    if (hi[a] > lo[a] && slack > worst) worst = slack, axis = a;
  }
  if (!(hi[axis] > lo[axis])) return;  // all at one point: a leaf however many
  // Median split; ties by id, so the tree is a function of the input alone.
  const int middle = begin + m / 2;
  std::nth_element(id_.begin() + begin, id_.begin() + middle, id_.begin() + end, [&](int a, int b) {
    const double pa = point[a][axis], pb = point[b][axis];
    return pa < pb || (pa == pb && a < b);
  });
  const int child = int(node_.size());
  node_[at].child = child;
  node_.emplace_back();
  node_.emplace_back();
  build_node(child, begin, middle, point, weight);
  build_node(child + 1, middle, end, point, weight);
}

template class LiftedTree<2>;
template class LiftedTree<3>;

}  // namespace opd
