#include "opd/lifted_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <Eigen/Dense>

namespace opd {
namespace {
// Sites per leaf: a leaf's sites are tested two at a time against the cell's
// vertices (may_cut), a node costs one bound per vertex; docs/kernel.md has
// the measurements behind the size.
constexpr int kLeafSize = 64;
// Sites a node's quadric is fitted on, at most (see build_node).
constexpr int kFitSites = 256;
}  // namespace

template <int D>
void LiftedTree<D>::build(const Vec<D>* points, const double* weight, const std::uint8_t* hidden, int n) {
  node_.clear();
  id_.clear();
  entry_of_.clear();
  for (int k = 0; k < n; ++k)
    if (!hidden[k]) id_.push_back(k);
  if (id_.empty()) return;
  node_.reserve(4 * (id_.size() / kLeafSize + 1));
  node_.emplace_back();
  build_node(0, 0, int(id_.size()), points, weight);
  const std::size_t m = id_.size();
  entry_of_.assign(n, -1);
  for (std::size_t e = 0; e < m; ++e) entry_of_[id_[e]] = int(e);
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
  // Least-squares fit of gamma = |u|^2 - w on 1, u_a and u_a^2 (the axes scaled
  // to [-1, 1] for the conditioning): a slope and per-axis curvatures. Any
  // slope and curvatures >= 0 give a valid bound; these a tight one where the
  // lifted points are nearly such a quadric. A negative curvature is set to 0
  // and the slope fitted again without it. Large nodes are fitted on every
  // stride-th site (the fit sets only the bound's tightness; the floor below
  // is over all of them).
  const int m = end - begin;
  const int stride = std::max(1, m / kFitSites);
  const Vec<D> half = (lo - origin).cwiseAbs().cwiseMax((hi - origin).cwiseAbs());
  Vec<D> scale;
  for (int a = 0; a < D; ++a) scale[a] = half[a] > 0 ? 1 / half[a] : 0.0;
  constexpr int K = 2 * D + 1;
  // Least squares of gamma - fixed.(u_a^2) on 1, u_a and, unless `fixed`, u_a^2;
  // returns the slope and the curvatures (`fixed`'s when given).
  const auto fit = [&](const Vec<D>* fixed) {
    // The normal equations' upper triangle, accumulated in plain arrays.
    double upper[K][K] = {}, moment[K] = {};
    for (int e = begin; e < end; e += stride) {
      const Vec<D> u = point[id_[e]] - origin;
      double row[K];
      row[0] = 1;
      for (int a = 0; a < D; ++a) {
        row[1 + a] = u[a] * scale[a];
        row[1 + D + a] = fixed ? 0.0 : row[1 + a] * row[1 + a];
      }
      const double g = u.squaredNorm() - weight[id_[e]] - (fixed ? fixed->dot(u.cwiseAbs2()) : 0.0);
      for (int i = 0; i < K; ++i) {
        moment[i] += g * row[i];
        for (int j = i; j < K; ++j) upper[i][j] += row[i] * row[j];
      }
    }
    Eigen::Matrix<double, K, K> normal;
    Eigen::Matrix<double, K, 1> rhs;
    for (int i = 0; i < K; ++i) {
      rhs[i] = moment[i];
      for (int j = i; j < K; ++j) normal(i, j) = normal(j, i) = upper[i][j];
    }
    // Unused or degenerate columns (fixed curvatures, no extent along an
    // axis) get a unit diagonal and a zero coefficient.
    for (int k = 0; k < K; ++k)
      if (!(normal(k, k) > 0)) normal(k, k) = 1;
    const Eigen::Matrix<double, K, 1> c = normal.ldlt().solve(rhs);
    Vec<D> slope = Vec<D>::Zero(), kappa = fixed ? *fixed : Vec<D>::Zero();
    if (c.allFinite() && m > K)
      for (int a = 0; a < D; ++a) {
        slope[a] = c[1 + a] * scale[a];
        if (!fixed) kappa[a] = c[1 + D + a] * scale[a] * scale[a];
      }
    return std::make_pair(slope, kappa);
  };
  auto [slope, curvature] = fit(nullptr);
  if (!(curvature.minCoeff() >= 0)) {  // the slope again, with the curvatures >= 0 kept
    const Vec<D> kept = curvature.cwiseMax(0.0);
    std::tie(slope, curvature) = fit(&kept);
  }
  double floor = std::numeric_limits<double>::infinity(), magnitude = 0;
  for (int e = begin; e < end; ++e) {
    const Vec<D> u = point[id_[e]] - origin;
    const double u2 = u.squaredNorm(), su = slope.dot(u), ku = curvature.dot(u.cwiseAbs2());
    floor = std::min(floor, u2 - weight[id_[e]] - su - ku);
    magnitude = std::max(magnitude, u2 + std::abs(weight[id_[e]]) + std::abs(su) + ku);
  }
  {
    Node& node = node_[at];
    node.origin = origin;
    node.half = half;
    node.slope = slope;
    node.kappa = curvature;
    for (int a = 0; a < D; ++a)
      node.inverse_2kappa[a] = curvature[a] > 0 ? 0.5 / curvature[a] : std::numeric_limits<double>::max();
    node.floor = floor - 1e-12 * magnitude;  // the rounding of gamma_j - slope.u_j - sum kappa_a u_ja^2
    node.begin = begin;
    node.end = end;
    node.child = -1;
  }
  if (m <= kLeafSize) return;
  // Split along the largest kappa_a extent_a^2: the extent in the frame where
  // the lifted points are a round paraboloid, so boxes stay compact there,
  // where relaxing the sites to their box costs least (kappa = 1 for
  // unweighted sites: the longest axis; 1e4 along y for generators squashed
  // 100 times in y, whose boxes must then be 100 times thinner in y).
  if (!(curvature.maxCoeff() > 0)) curvature.setOnes();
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
