// A k-d tree over weighted sites with, per node, a lower bound on the power
// of its sites at any point: the termination test of a power cell that does
// not assume the site is inside or near its cell (PowerDiagram's fallback
// when the security radius is not tight, see power_diagram.cpp); and, by its
// boxes, the candidates of cells where the uniform grid is too coarse
// (clustered sites: for_each_leaf_within).
//
// Lifted bound. For a node with origin o (its box centre), site j at
// u_j = x_j - o with weight w_j, and a point v = o + z:
//   pow_j(v) = |v - x_j|^2 - w_j = |z|^2 - 2 z.u_j + gamma_j,  gamma_j = |u_j|^2 - w_j.
// With any slope b, any curvatures kappa_a >= 0 and
// floor = min_j (gamma_j - b.u_j - sum_a kappa_a u_ja^2) over the node,
//   pow_j(v) >= |z|^2 + floor + sum_a (g_a u_ja + kappa_a u_ja^2),  g = b - 2z,
//            >= |z|^2 + floor + sum_a q_a,  q_a = min over |u| <= half_a of g_a u + kappa_a u^2,
// half_a = max(|lo_a|, |hi_a|), [lo, hi] the box of the u_j. In closed form
// q_a = s (kappa_a s - |g_a|) with s = min(|g_a| / (2 kappa_a), half_a) (s = half_a
// when kappa_a = 0: the plane's -|g_a| half_a). The bound holds for every b and
// kappa >= 0; they are the least-squares fit of gamma on u and u_a^2, which makes
// it tight where the lifted points (x_j, |x_j|^2 - w_j) lie near such a
// quadric: unweighted points (gamma = |u|^2, exactly), and also affine images
// of such sets, the squashed generators of stretched cells whose sites lie far
// from their cells (gamma = u^T M u + affine, M = A A^T for the stretch A,
// axis-aligned or nearly so per node). A plane alone left a slack of
// kappa_a half_a^2 per axis: the width of a leaf squared, against power gaps of
// a cell's size squared.
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "opd/geometry.h"

namespace opd {

template <int D>
class LiftedTree {
 public:
  struct Node {
    Vec<D> origin;  // world coordinates
    Vec<D> half;    // max(|lo|, |hi|) per axis, [lo, hi] the box of the node's sites relative to origin
    Vec<D> slope;
    Vec<D> kappa;        // curvatures, >= 0
    Vec<D> inverse_2kappa;  // 1 / (2 kappa_a), the largest double where kappa_a = 0
    double floor;   // min_j (gamma_j - slope.u_j - sum_a kappa_a u_ja^2), lowered by its rounding error
    int begin, end; // entries [begin, end)
    int child;      // children child and child + 1; -1 for a leaf
  };

  // Over points[k], weight[k] for the k with hidden[k] == 0 (k is reported as
  // the entry's id). Deterministic: a function of the input only.
  void build(const Vec<D>* points, const double* weight, const std::uint8_t* hidden, int n);

  const std::vector<Node>& nodes() const { return node_; }
  int id(int entry) const { return id_[entry]; }
  // The leaf holding site `id` (one of build's k with hidden[k] == 0), found
  // from the root by the site's entry: its sites are near it in the tree's
  // split order, about kLeafSize of them.
  const Node& leaf_of(int id) const {
    const int e = entry_of_[id];
    int at = 0;
    while (node_[at].child >= 0) {
      const int c = node_[at].child;
      at = e < node_[c].end ? c : c + 1;
    }
    return node_[at];
  }
  bool empty() const { return node_.empty(); }

  // Calls visit(begin, end) for the entries [begin, end) of each leaf whose
  // box comes within sqrt(radius2) of x (rounding on the safe side), nearer
  // boxes first: every site within that distance of x is in one of them.
  template <class Visit>
  void for_each_leaf_within(const Vec<D>& x, double radius2, Visit&& visit) const {
    if (node_.empty()) return;
    // A box is origin +- half; its squared distance from x, a little low (the
    // box's own rounding).
    const auto box_distance2 = [&](const Node& node) {
      double d2 = 0;
      for (int a = 0; a < D; ++a) {
        const double gap = std::abs(x[a] - node.origin[a]) - node.half[a];
        d2 += gap > 0 ? gap * gap : 0.0;
      }
      return d2 * (1 - 1e-9);
    };
    if (box_distance2(node_[0]) > radius2) return;
    // Nearer child last, so popped first: one entry per level at most, and
    // a median-split tree of 2^31 sites has fewer than 32 levels.
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = node_[stack[--top]];
      if (node.child < 0) {
        visit(node.begin, node.end);
        continue;
      }
      const double d0 = box_distance2(node_[node.child]), d1 = box_distance2(node_[node.child + 1]);
      const int near = d0 <= d1 ? node.child : node.child + 1;
      const int far = near == node.child ? node.child + 1 : node.child;
      if (std::max(d0, d1) <= radius2) stack[top++] = far;
      if (std::min(d0, d1) <= radius2) stack[top++] = near;
    }
  }
  // Per entry (the order of for_each_leaf_within's ranges): its site's
  // coordinate along `axis`.
  const double* coordinates(int axis) const { return coordinate_[axis].data(); }

  // Lower bound, over the node's sites j and the points v = x_i + y[k]
  // (k < count: a cell's vertices in site i's local coordinates, all within
  // `radius` of x_i; t = x_i - node.origin, w_i its weight), of
  // pow_j(v) - pow_i(v), minus a rounding allowance: > 0 proves that no site
  // of the node has a lower power than site i at any of these points. With
  // z = y + t, |z|^2 - |y|^2 = |t|^2 + 2 y.t, so per point
  //   bound = |t|^2 + floor + w_i + sum_a (2 y_a t_a + q_a),  g = slope - 2t - 2y.
  static double margin(const Node& node, const Vec<D>& t, double w_i, const Vec<D>* y, int count, double radius) {
    const double base = t.squaredNorm() + node.floor + w_i;
    const Vec<D> c = node.slope - 2 * t;
    double low = std::numeric_limits<double>::infinity();
    for (int k = 0; k < count; ++k) {
      double bound = base;
      for (int a = 0; a < D; ++a) {
        const double y2 = 2 * y[k][a];
        const double abs_g = std::abs(c[a] - y2);
        const double p = abs_g * node.inverse_2kappa[a];
        const double s = p < node.half[a] ? p : node.half[a];
        bound += y2 * t[a] + s * (node.kappa[a] * s - abs_g);
      }
      low = low < bound ? low : bound;
    }
    return low - allowance(node, t, c, w_i, radius);
  }

  // margin() of two nodes, t0 and t1 their t, in one pass over the points:
  // the same operations in the same order, so the same values.
  static void margins(const Node& n0, const Node& n1, const Vec<D>& t0, const Vec<D>& t1, double w_i,
                      const Vec<D>* y, int count, double radius, double out[2]) {
#if defined(__SSE2__)
    const Vec<D> c0 = n0.slope - 2 * t0, c1 = n1.slope - 2 * t1;
    const __m128d base = _mm_set_pd(t1.squaredNorm() + n1.floor + w_i, t0.squaredNorm() + n0.floor + w_i);
    __m128d c[D], t[D], half[D], kappa[D], inverse[D];
    for (int a = 0; a < D; ++a) {
      c[a] = _mm_set_pd(c1[a], c0[a]);
      t[a] = _mm_set_pd(t1[a], t0[a]);
      half[a] = _mm_set_pd(n1.half[a], n0.half[a]);
      kappa[a] = _mm_set_pd(n1.kappa[a], n0.kappa[a]);
      inverse[a] = _mm_set_pd(n1.inverse_2kappa[a], n0.inverse_2kappa[a]);
    }
    const __m128d sign = _mm_set1_pd(-0.0);
    __m128d low = _mm_set1_pd(std::numeric_limits<double>::infinity());
    for (int k = 0; k < count; ++k) {
      __m128d bound = base;
      for (int a = 0; a < D; ++a) {
        const __m128d y2 = _mm_set1_pd(2 * y[k][a]);
        const __m128d abs_g = _mm_andnot_pd(sign, _mm_sub_pd(c[a], y2));
        const __m128d s = _mm_min_pd(_mm_mul_pd(abs_g, inverse[a]), half[a]);  // p < half ? p : half
        const __m128d q = _mm_mul_pd(s, _mm_sub_pd(_mm_mul_pd(kappa[a], s), abs_g));
        bound = _mm_add_pd(bound, _mm_add_pd(_mm_mul_pd(y2, t[a]), q));
      }
      low = _mm_min_pd(low, bound);
    }
    _mm_storeu_pd(out, low);
    out[0] -= allowance(n0, t0, c0, w_i, radius);
    out[1] -= allowance(n1, t1, c1, w_i, radius);
#else
    out[0] = margin(n0, t0, w_i, y, count, radius);
    out[1] = margin(n1, t1, w_i, y, count, radius);
#endif
  }

  // The entries e of leaf `node` whose site j may cut a cell with vertices
  // x_i + y[k] (k < count), site i at x with weight w_i: those with
  // (x_j - x_i).y[k] > level_j = (|x_j - x_i|^2 + w_i - w_j) / 2 for some k,
  // as evaluated (a site left out has every vertex in its half-plane, to
  // rounding: its clip would change nothing). Written to `out` (room for the
  // leaf's entries); returns how many.
  int may_cut(const Node& node, const Vec<D>& x, double w_i, const Vec<D>* y, int count, int* out) const {
    int found = 0;
    int e = node.begin;
#if defined(__SSE2__)
    for (; e + 2 <= node.end; e += 2) {
      __m128d d[D], d2 = _mm_setzero_pd();
      for (int a = 0; a < D; ++a) {
        d[a] = _mm_sub_pd(_mm_loadu_pd(coordinate_[a].data() + e), _mm_set1_pd(x[a]));
        d2 = _mm_add_pd(d2, _mm_mul_pd(d[a], d[a]));
      }
      const __m128d level =
          _mm_mul_pd(_mm_set1_pd(0.5), _mm_add_pd(d2, _mm_sub_pd(_mm_set1_pd(w_i), _mm_loadu_pd(weight_.data() + e))));
      __m128d highest = _mm_set1_pd(-std::numeric_limits<double>::infinity());
      for (int k = 0; k < count; ++k) {
        __m128d dot = _mm_mul_pd(d[0], _mm_set1_pd(y[k][0]));
        for (int a = 1; a < D; ++a) dot = _mm_add_pd(dot, _mm_mul_pd(d[a], _mm_set1_pd(y[k][a])));
        highest = _mm_max_pd(highest, dot);
      }
      const int cuts = _mm_movemask_pd(_mm_cmpgt_pd(highest, level));
      out[found] = e;
      found += cuts & 1;
      out[found] = e + 1;
      found += cuts >> 1;
    }
#endif
    for (; e < node.end; ++e) {
      double d[D], d2 = 0;
      for (int a = 0; a < D; ++a) {
        d[a] = coordinate_[a][e] - x[a];
        d2 += d[a] * d[a];
      }
      const double level = 0.5 * (d2 + (w_i - weight_[e]));
      double highest = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < count; ++k) {
        double dot = d[0] * y[k][0];
        for (int a = 1; a < D; ++a) dot += d[a] * y[k][a];
        highest = std::max(highest, dot);
      }
      out[found] = e;
      found += highest > level;
    }
    return found;
  }

 private:
  // The terms' magnitudes bound the rounding error of a margin's bounds.
  static double allowance(const Node& node, const Vec<D>& t, const Vec<D>& c, double w_i, double radius) {
    double scale = t.squaredNorm() + std::abs(node.floor) + std::abs(w_i);
    for (int a = 0; a < D; ++a)
      scale += 2 * radius * std::abs(t[a]) +
               (std::abs(c[a]) + 2 * radius + node.kappa[a] * node.half[a]) * node.half[a];
    return 1e-12 * scale;
  }

  void build_node(int at, int begin, int end, const Vec<D>* point, const double* weight);

  std::vector<Node> node_;
  std::vector<int> id_;
  std::vector<int> entry_of_;  // per id, its entry (-1: hidden)
  // Per entry, in tree order: its site's coordinates (one array per axis) and weight.
  std::vector<double> coordinate_[D];
  std::vector<double> weight_;
};

}  // namespace opd
