// A k-d tree over weighted sites with, per node, a lower bound on the power
// of its sites at any point: the termination test of a power cell that does
// not assume the site is inside or near its cell (PowerDiagram's fallback
// when the security radius is not tight, see power_diagram.cpp).
//
// Lifted bound. For a node with origin o (its box centre), site j at
// u_j = x_j - o with weight w_j, and a point v = o + z:
//   pow_j(v) = |v - x_j|^2 - w_j = |z|^2 - 2 z.u_j + gamma_j,  gamma_j = |u_j|^2 - w_j.
// With any slope b and floor = min_j (gamma_j - b.u_j) over the node,
//   pow_j(v) >= |z|^2 + floor + (b - 2z).u_j >= |z|^2 + floor + sum_a min(g_a lo_a, g_a hi_a),
// g = b - 2z, [lo, hi] the box of the u_j. The bound holds for every b; the
// slope is the least-squares fit of gamma on u, which makes it tight where the
// lifted points (x_j, |x_j|^2 - w_j) lie near a plane: unweighted points
// (gamma ~ |u|^2 over a small box), and also affine images of such sets, the
// squashed generators of stretched cells whose sites lie far from their cells.
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "opd/geometry.h"

namespace opd {

template <int D>
class LiftedTree {
 public:
  struct Node {
    Vec<D> origin;  // world coordinates
    Vec<D> lo, hi;  // box of the node's sites, relative to origin
    Vec<D> slope;
    double floor;   // min_j (gamma_j - slope.u_j), lowered by its rounding error
    int begin, end; // entries [begin, end)
    int child;      // children child and child + 1; -1 for a leaf
  };

  // Over points[k], weight[k] for the k with hidden[k] == 0 (k is reported as
  // the entry's id). Deterministic: a function of the input only.
  void build(const Vec<D>* points, const double* weight, const std::uint8_t* hidden, int n);

  const std::vector<Node>& nodes() const { return node_; }
  int id(int entry) const { return id_[entry]; }
  bool empty() const { return node_.empty(); }

  // Lower bound, over the node's sites j and the points v = x_i + y[k]
  // (k < count: a cell's vertices in site i's local coordinates, all within
  // `radius` of x_i; t = x_i - node.origin, w_i its weight), of
  // pow_j(v) - pow_i(v), minus a rounding allowance: > 0 proves that no site
  // of the node has a lower power than site i at any of these points. With
  // z = y + t, |z|^2 - |y|^2 = |t|^2 + 2 y.t, so per point
  //   bound = |t|^2 + floor + w_i + 2 y.t + sum_a min(g_a lo_a, g_a hi_a),  g = slope - 2t - 2y.
  static double margin(const Node& node, const Vec<D>& t, double w_i, const Vec<D>* y, int count, double radius) {
    const double base = t.squaredNorm() + node.floor + w_i;
    const Vec<D> c = node.slope - 2 * t;
    double low = std::numeric_limits<double>::infinity();
    for (int k = 0; k < count; ++k) {
      double bound = base;
      for (int a = 0; a < D; ++a) {
        const double g = c[a] - 2 * y[k][a];
        const double l = g * node.lo[a], h = g * node.hi[a];
        bound += 2 * y[k][a] * t[a] + (l < h ? l : h);
      }
      low = low < bound ? low : bound;
    }
    // The terms' magnitudes bound the rounding error of `bound`.
    double scale = t.squaredNorm() + std::abs(node.floor) + std::abs(w_i);
    for (int a = 0; a < D; ++a)
      scale += 2 * radius * std::abs(t[a]) +
               (std::abs(c[a]) + 2 * radius) * std::max(std::abs(node.lo[a]), std::abs(node.hi[a]));
    return low - 1e-12 * scale;
  }

 private:
  void build_node(int at, int begin, int end, const Vec<D>* point, const double* weight);

  std::vector<Node> node_;
  std::vector<int> id_;
};

}  // namespace opd
