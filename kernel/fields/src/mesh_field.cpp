#include "opd/mesh_field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>

#include "opd/box_index.h"

namespace opd {

template <int D>
struct MeshField<D>::Data {
  Points<D> nodes;
  std::vector<Element> elements;
  std::vector<double> values;
  std::vector<Eigen::Matrix<double, D, D>> inverse;  // per element: lambda_1..D = inverse (x - v0)
  BoxIndex<D> index;
  std::vector<Vec<D>> gradient;                      // recovered, per node
  std::vector<Eigen::Matrix<double, D, D>> hessian;  // recovered, per node
  double feature = 0;
};

namespace {

constexpr double kInsideTolerance = 1e-10;

// Coefficients of a full quadratic in D variables: 1 + D + D (D + 1) / 2.
template <int D>
constexpr int quadratic_terms() {
  return 1 + D + D * (D + 1) / 2;
}

}  // namespace

template <int D>
MeshField<D>::MeshField(Points<D> nodes, std::vector<Element> elements, std::vector<double> values,
                        std::string description)
    : description_(std::move(description)) {
  auto d = std::make_unique<Data>();
  const int n = int(nodes.cols());
  if (elements.empty()) throw std::invalid_argument(description_ + ": the mesh has no elements");
  if (int(values.size()) != n)
    throw std::invalid_argument(description_ + ": " + std::to_string(values.size()) + " values for " +
                                std::to_string(n) + " nodes");
  for (int k = 0; k < n; ++k) {
    if (!nodes.col(k).allFinite())
      throw std::invalid_argument(description_ + ": node " + std::to_string(k + 1) + " has a non-finite coordinate");
    if (!std::isfinite(values[k]))
      throw std::invalid_argument(description_ + ": the value at node " + std::to_string(k + 1) + " is not finite");
  }
  const int m = int(elements.size());
  d->inverse.resize(m);
  std::vector<Box<D>> boxes(m);
  std::vector<double> diameter(m);
  for (int e = 0; e < m; ++e) {
    for (int v : elements[e])
      if (v < 0 || v >= n)
        throw std::invalid_argument(description_ + ": element " + std::to_string(e + 1) + " uses node " +
                                    std::to_string(v + 1) + " of " + std::to_string(n));
    Eigen::Matrix<double, D, D> t;
    const Vec<D> v0 = nodes.col(elements[e][0]);
    Box<D> box{v0, v0};
    double longest = 0;
    for (int a = 0; a < D; ++a) {
      const Vec<D> va = nodes.col(elements[e][a + 1]);
      t.col(a) = va - v0;
      box.lo = box.lo.cwiseMin(va);
      box.hi = box.hi.cwiseMax(va);
      longest = std::max(longest, t.col(a).norm());
    }
    boxes[e] = box;
    diameter[e] = (box.hi - box.lo).norm();
    // Measure relative to the longest edge from v0 to the power D.
    if (!(std::abs(t.determinant()) > 1e-12 * std::pow(longest, D)))
      throw std::invalid_argument(description_ + ": element " + std::to_string(e + 1) + " has no " +
                                  (D == 2 ? "area" : "volume"));
    d->inverse[e] = t.inverse();
  }
  d->index = BoxIndex<D>(boxes);
  std::nth_element(diameter.begin(), diameter.begin() + m / 2, diameter.end());
  d->feature = diameter[m / 2];

  // Node -> elements (CSR), for the patches of the recovery.
  std::vector<int> start(n + 1, 0), incident;
  for (const Element& el : elements)
    for (int v : el) ++start[v + 1];
  for (int k = 0; k < n; ++k) start[k + 1] += start[k];
  incident.resize(start[n]);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int e = 0; e < m; ++e)
      for (int v : elements[e]) incident[fill[v]++] = e;
  }
  constexpr int terms = quadratic_terms<D>();
  d->gradient.assign(n, Vec<D>::Zero());
  d->hessian.assign(n, Eigen::Matrix<double, D, D>::Zero());
  std::vector<int> mark(n, -1), patch, frontier, next;
  for (int k = 0; k < n; ++k) {
    if (start[k] == start[k + 1]) continue;  // a node no element uses: never interpolated
    patch.assign(1, k);
    mark[k] = k;
    frontier.assign(1, k);
    for (int ring = 0; ring < 4 && int(patch.size()) < terms + 2 && !frontier.empty(); ++ring) {
      next.clear();
      for (int p : frontier)
        for (int s = start[p]; s < start[p + 1]; ++s)
          for (int v : elements[incident[s]])
            if (mark[v] != k) {
              mark[v] = k;
              patch.push_back(v);
              next.push_back(v);
            }
      frontier.swap(next);
    }
    const Vec<D> center = nodes.col(k);
    double scale = 0;
    for (int p : patch) scale = std::max(scale, (nodes.col(p) - center).norm());
    const bool quadratic = int(patch.size()) >= terms + 2;
    const int cols = quadratic ? terms : 1 + D;
    Eigen::MatrixXd a(patch.size(), cols);
    Eigen::VectorXd b(patch.size());
    for (int r = 0; r < int(patch.size()); ++r) {
      const Vec<D> y = (nodes.col(patch[r]) - center) / scale;
      int c = 0;
      a(r, c++) = 1;
      for (int i = 0; i < D; ++i) a(r, c++) = y[i];
      if (quadratic)
        for (int i = 0; i < D; ++i)
          for (int j = i; j < D; ++j) a(r, c++) = i == j ? 0.5 * y[i] * y[i] : y[i] * y[j];
      b[r] = values[patch[r]];
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
    if (qr.rank() < cols) continue;  // a degenerate patch (all nodes on a line): no recovery
    const Eigen::VectorXd coef = qr.solve(b);
    int c = 1;
    for (int i = 0; i < D; ++i) d->gradient[k][i] = coef[c++] / scale;
    if (quadratic)
      for (int i = 0; i < D; ++i)
        for (int j = i; j < D; ++j) {
          const double h = coef[c++] / (scale * scale);
          d->hessian[k](i, j) = h;
          d->hessian[k](j, i) = h;
        }
  }
  d->nodes = std::move(nodes);
  d->elements = std::move(elements);
  d->values = std::move(values);
  data_ = std::move(d);
}

template <int D>
MeshField<D>::~MeshField() = default;

template <int D>
int MeshField<D>::locate(const Vec<D>& x, double* lambda) const {
  const Data& d = *data_;
  int best = -1;
  double best_min = -std::numeric_limits<double>::infinity();
  double l[D + 1];
  d.index.any_at(x, [&](int e) {
    const Vec<D> r = d.inverse[e] * (x - d.nodes.col(d.elements[e][0]));
    double lowest = 1 - r.sum();
    l[0] = lowest;
    for (int a = 0; a < D; ++a) {
      l[a + 1] = r[a];
      lowest = std::min(lowest, r[a]);
    }
    if (lowest > best_min) {
      best_min = lowest;
      best = e;
      for (int a = 0; a <= D; ++a) lambda[a] = l[a];
    }
    return lowest >= 0;
  });
  return best_min >= -kInsideTolerance ? best : -1;
}

template <int D>
template <int Order>
void MeshField<D>::evaluate(const PointBatch& batch, double* out) const {
  const Data& d = *data_;
  constexpr int per = Order == 0 ? 1 : Order == 1 ? 3 : 6;
  for (int k = 0; k < batch.size; ++k) {
    Vec<D> x;
    x[0] = batch.x[k];
    x[1] = batch.y[k];
    if constexpr (D == 3) x[2] = batch.z ? batch.z[k] : 0.0;
    double lambda[D + 1];
    const int e = x.allFinite() ? locate(x, lambda) : -1;
    double* o = out + per * k;
    if (e < 0) {
      for (int c = 0; c < per; ++c) o[c] = std::nan("");
      continue;
    }
    const Element& el = d.elements[e];
    if constexpr (Order == 0) {
      double f = 0;
      for (int a = 0; a <= D; ++a) f += lambda[a] * d.values[el[a]];
      o[0] = f;
    } else if constexpr (Order == 1) {
      Vec<D> g = Vec<D>::Zero();
      for (int a = 0; a <= D; ++a) g += lambda[a] * d.gradient[el[a]];
      o[0] = g[0];
      o[1] = g[1];
      o[2] = D == 3 ? g[D - 1] : 0.0;
    } else {
      Eigen::Matrix<double, D, D> h = Eigen::Matrix<double, D, D>::Zero();
      for (int a = 0; a <= D; ++a) h += lambda[a] * d.hessian[el[a]];
      for (int c = 0; c < 6; ++c) o[c] = 0;
      o[0] = h(0, 0);
      o[1] = h(1, 1);
      o[3] = h(0, 1);
      if constexpr (D == 3) {
        o[2] = h(2, 2);
        o[4] = h(0, 2);
        o[5] = h(1, 2);
      }
    }
  }
}

template <int D>
void MeshField<D>::values(const PointBatch& batch, double* out) const {
  evaluate<0>(batch, out);
}
template <int D>
void MeshField<D>::gradients(const PointBatch& batch, double* out) const {
  evaluate<1>(batch, out);
}
template <int D>
void MeshField<D>::hessians(const PointBatch& batch, double* out) const {
  evaluate<2>(batch, out);
}
template <int D>
double MeshField<D>::feature_size() const {
  return data_->feature;
}
template <int D>
int MeshField<D>::node_count() const {
  return int(data_->nodes.cols());
}
template <int D>
int MeshField<D>::element_count() const {
  return int(data_->elements.size());
}
template <int D>
const Points<D>& MeshField<D>::nodes() const {
  return data_->nodes;
}
template <int D>
const std::vector<typename MeshField<D>::Element>& MeshField<D>::elements() const {
  return data_->elements;
}
template <int D>
const std::vector<double>& MeshField<D>::node_values() const {
  return data_->values;
}
template <int D>
Vec<D> MeshField<D>::node_gradient(int n) const {
  return data_->gradient[n];
}
template <int D>
Eigen::Matrix<double, D, D> MeshField<D>::node_hessian(int n) const {
  return data_->hessian[n];
}

template class MeshField<2>;
template class MeshField<3>;

}  // namespace opd
