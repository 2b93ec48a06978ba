// Quadrature rules on the reference triangle, tetrahedron and segment.
//
// The integrator fans every cell into simplices and applies one of these rules
// to each, so the rules are built once (on first use, thread-safely) and handed
// out by const reference. Every rule is symmetric where a table exists, has
// positive weights and points strictly inside the simplex, and its `degree` is
// the true one: exact for every polynomial of total degree <= degree, not for
// some polynomial of degree + 1 (tests/kernel/test_quadrature.cpp checks both).
// Where the rules come from, and how many points each degree costs:
// docs/quadrature.md. Thread safety: every function may be called from any
// thread; the references returned stay valid for the program's lifetime.
#pragma once

#include <vector>

namespace opd {

// A rule on the reference simplex. Point q is v0 + a[q](v1-v0) + b[q](v2-v0)
// on a triangle, v0 + a[q](v1-v0) + b[q](v2-v0) + c[q](v3-v0) on a
// tetrahedron (c is empty for triangles). The weights sum to 1, so
//   integral over the simplex of f  ~=  measure * sum_q weight[q] f(point q).
struct SimplexRule {
  int degree = 0;  // highest total degree integrated exactly
  std::vector<double> a, b, c;
  std::vector<double> weight;
  int size() const { return int(weight.size()); }
};

// A rule on [0, 1]: integral of f ~= sum_q weight[q] f(t[q]); weights sum to 1.
struct SegmentRule {
  int degree = 0;
  std::vector<double> t, weight;
  int size() const { return int(weight.size()); }
};

// The cheapest available rule with rule.degree >= degree (degree 0 gives the
// degree-1 rule). Throws std::invalid_argument outside 0..max_*_degree().
const SimplexRule& triangle_rule(int degree);
const SimplexRule& tetrahedron_rule(int degree);

// The n-point Gauss-Legendre rule on [0, 1] (degree 2n - 1), nodes ascending.
// Throws std::invalid_argument outside 1..max_gauss_legendre_points().
const SegmentRule& gauss_legendre(int points);

// `base` (a rule on the triangle, dimension 2, or tetrahedron, 3) applied on
// each simplex of `levels` regular refinements of the reference simplex (4 /
// 8 children per level: edge midpoints; a tetrahedron's octahedron split
// along one diagonal): base.size() * 4^levels (8^levels) points, weights
// scaled by the children's measures. Same degree (exact on each child), but
// for a function that is smooth only piecewise (an image, P1 data) the error
// falls with the children's size. levels = 0 returns base. Throws
// std::invalid_argument for a dimension other than 2 or 3 or levels outside
// 0..kMaxSubdivision. Built once per (base, levels), thread-safely.
constexpr int kMaxSubdivision = 6;
const SimplexRule& subdivided_rule(const SimplexRule& base, int dimension, int levels);

int max_triangle_degree();
int max_tetrahedron_degree();
int max_gauss_legendre_points();

}  // namespace opd
