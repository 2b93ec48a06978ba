// The lifted k-d tree's bounds (lifted_tree.h) against brute force: a node's
// margin never exceeds the least power difference over its sites and the
// query points, the two-node pass gives the scalar values bit for bit, and a
// leaf's may_cut leaves out no site whose bisector passes beyond a query point
// (computed in long double); the fitted curvatures match the closed form where
// there is one. Sites: uniform with small weights, weights spread over 1e6 h^2,
// and squashed generators (sites far from their cells).
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "opd/lifted_tree.h"

using namespace opd;

namespace {

template <int D>
struct TreeSites {
  std::vector<Vec<D>> point;
  std::vector<double> weight;
  std::vector<std::uint8_t> hidden;
};

template <int D>
TreeSites<D> make_sites(std::mt19937_64& rng, int n, int kind) {
  std::uniform_real_distribution<double> u(0, 1);
  const double h2 = std::pow(1.0 / n, 2.0 / D);
  TreeSites<D> s;
  for (int i = 0; i < n; ++i) {
    Vec<D> p;
    for (int a = 0; a < D; ++a) p[a] = u(rng);
    double w = 0.3 * h2 * u(rng);
    if (kind == 1) w = 1e6 * h2 * u(rng);
    if (kind == 2) {
      // The generators of the unit diagram stretched 100 times along the last
      // axis: the sites squashed 100 times, w = |y|^2 - |p|^2 (see
      // test_power_diagram.cpp's affine_image).
      Vec<D> y = p;
      y[D - 1] /= 100;
      w = y.squaredNorm() - p.squaredNorm() + w;
      p = y;
    }
    s.point.push_back(p);
    s.weight.push_back(w);
    s.hidden.push_back(u(rng) < 0.02);  // a few hidden sites: never in the tree
  }
  return s;
}

template <int D>
void check_tree(int n, int kind) {
  std::mt19937_64 rng(101 + kind);
  const TreeSites<D> s = make_sites<D>(rng, n, kind);
  LiftedTree<D> tree;
  tree.build(s.point.data(), s.weight.data(), s.hidden.data(), n);
  const auto& nodes = tree.nodes();
  REQUIRE(nodes.size() > 7);  // a tree several levels deep
  // The fitted curvatures against the closed form: gamma = |u|^2 - w is |u|^2
  // up to the small weights for uniform sites (kappa = 1), and the squashed
  // generators' |p|^2 = |y|^2 + (100^2 - 1) y_last^2 up to an affine term
  // (kappa = 1, .., 1e4). Spread weights have no such form.
  int fitted = 0;
  for (const auto& node : nodes) {
    if (kind == 1 || node.end - node.begin < 64) continue;
    for (int a = 0; a < D; ++a) {
      const double expected = kind == 2 && a == D - 1 ? 1e4 : 1.0;
      CHECK(std::abs(node.kappa[a] - expected) <= 0.1 * expected);
      CHECK(node.inverse_2kappa[a] == doctest::Approx(0.5 / node.kappa[a]));
    }
    ++fitted;
  }
  CHECK((kind == 1 || fitted > 7));
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<int> entries(n);
  int checked_nodes = 0, pruned = 0, found_cutting = 0;
  for (int query = 0; query < 40; ++query) {
    int i = int(u(rng) * n);
    // Spread weights: a heavy site, whose cell is not empty and bounds prune.
    for (int pick = 0; kind == 1 && pick < 40; ++pick) {
      const int j = int(u(rng) * n);
      if (s.weight[j] > s.weight[i]) i = j;
    }
    const Vec<D> x = s.point[i];
    const double w_i = s.weight[i];
    // Query points around a centre that lies, for squashed sites, far from x.
    Vec<D> centre;
    for (int a = 0; a < D; ++a) centre[a] = u(rng) - x[a];
    if (kind != 2) centre *= 0.05;
    const double spread = 0.05;
    std::vector<Vec<D>> y(3 + query % 6);
    double radius = 0;
    for (Vec<D>& v : y) {
      for (int a = 0; a < D; ++a) v[a] = centre[a] + spread * (u(rng) - 0.5);
      radius = std::max(radius, v.norm());
    }
    const int count = int(y.size());
    for (std::size_t at = 0; at < nodes.size(); ++at) {
      const auto& node = nodes[at];
      const Vec<D> t = x - node.origin;
      const double margin = LiftedTree<D>::margin(node, t, w_i, y.data(), count, radius);
      // Brute force: the least pow_j(v) - pow_i(v) over the node's sites.
      long double least = INFINITY;
      for (int e = node.begin; e < node.end; ++e) {
        const int j = tree.id(e);
        CHECK(!s.hidden[j]);
        for (const Vec<D>& v : y) {
          long double pj = -(long double)s.weight[j], pi = -(long double)w_i;
          for (int a = 0; a < D; ++a) {
            const long double world = (long double)x[a] + v[a];
            pj += (world - s.point[j][a]) * (world - s.point[j][a]);
            pi += (long double)v[a] * v[a];
          }
          least = std::min(least, pj - pi);
        }
      }
      CHECK(margin <= double(least) + 1e-15 * (1 + std::abs(double(least))));
      ++checked_nodes;
      pruned += margin > 0;
      if (node.child >= 0) {
        const auto& n0 = nodes[node.child];
        const auto& n1 = nodes[node.child + 1];
        double pair[2];
        LiftedTree<D>::margins(n0, n1, x - n0.origin, x - n1.origin, w_i, y.data(), count, radius, pair);
        CHECK(pair[0] == LiftedTree<D>::margin(n0, x - n0.origin, w_i, y.data(), count, radius));
        CHECK(pair[1] == LiftedTree<D>::margin(n1, x - n1.origin, w_i, y.data(), count, radius));
        continue;
      }
      // A leaf: may_cut keeps every site whose bisector passes clearly beyond a point.
      const int kept = tree.may_cut(node, x, w_i, y.data(), count, entries.data());
      const std::set<int> keep(entries.begin(), entries.begin() + kept);
      CHECK(int(keep.size()) == kept);
      for (int e : keep) CHECK((e >= node.begin && e < node.end));
      for (int e = node.begin; e < node.end; ++e) {
        const int j = tree.id(e);
        long double d2 = 0, highest = -INFINITY, scale = std::abs(w_i) + std::abs(s.weight[j]);
        long double d[D];
        for (int a = 0; a < D; ++a) {
          d[a] = (long double)s.point[j][a] - x[a];
          d2 += d[a] * d[a];
        }
        for (const Vec<D>& v : y) {
          long double dot = 0;
          for (int a = 0; a < D; ++a) dot += d[a] * v[a];
          highest = std::max(highest, dot);
          scale = std::max(scale, std::abs(dot));
        }
        const long double level = 0.5L * (d2 + ((long double)w_i - s.weight[j]));
        if (highest - level > 1e-13L * (scale + d2)) {
          CHECK(keep.count(e) == 1);
          ++found_cutting;
        }
      }
    }
  }
  // The checks above saw both outcomes.
  CHECK(pruned > 0);
  CHECK(pruned < checked_nodes);
  CHECK(found_cutting > 0);
}

}  // namespace

TEST_CASE("lifted tree: bounds below brute force, pair pass equal to the scalar one, leaves keep every cutting site") {
  for (int kind = 0; kind < 3; ++kind) {
    CAPTURE(kind);
    check_tree<2>(3000, kind);
    check_tree<3>(2000, kind);
  }
}
