// The rule families behind quadrature.h's tables (internal; tested directly).
#pragma once

#include "opd/quadrature.h"

namespace opd {

// The n-point Gauss-Jacobi rule on [0, 1] for the density
// (alpha + 1) (1 - t)^alpha, i.e. integral_0^1 (alpha+1)(1-t)^alpha f(t) dt
// ~= sum_q weight[q] f(t[q]); degree 2n - 1; alpha = 0 is Gauss-Legendre.
// 1 <= points <= max_gauss_legendre_points(), 0 <= alpha <= 2.
SegmentRule gauss_jacobi(int points, int alpha);

// Stroud's conical product (collapsed, Duffy) rules with `points` nodes per
// direction: points^2 (points^3) nodes, degree 2 * points - 1. These are what
// triangle_rule / tetrahedron_rule return above the tabled degrees.
SimplexRule conical_triangle_rule(int points);
SimplexRule conical_tetrahedron_rule(int points);

}  // namespace opd
