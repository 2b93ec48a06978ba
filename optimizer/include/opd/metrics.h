// Mesh-quality measures of the paper (section 6) and approximation errors.
//
// Per cell V_i, with H the Hessian of f, Hbar its average over the cell and
// |.| meaning absolute eigenvalues (so the measures exist for non-convex f):
//   Hessian variation  max_{x,y in V_i} ||H(x) - H(y)||_F   (over the cell's vertices and centroid:
//                      exact when H is affine, as for cubic f)
//   shape ratio        max_{x,y in V_i} sqrt((x-y)^T |Hbar| (x-y)) / (|V_i| sqrt(det |Hbar|))^(1/d)
//                      (the max of a convex function over a polytope is at vertices)
//   modified area      (rhobar^d det |Hbar|)^(1/(d+2)) |V_i|
// Good tessellations have similar values over all cells (small spread).
#pragma once

#include <vector>

#include "opd/energy.h"

namespace opd {

struct CellMetrics {
  std::vector<double> hessian_variation, shape_ratio, modified_area;  // one per cell; NaN for empty cells
};

template <int D>
CellMetrics cell_metrics(const PowerDiagram<D>& diagram, const ScalarField& f, const ScalarField* rho,
                         int quadrature_degree = 4);

// Summary statistics and a histogram of the finite values.
struct Summary {
  int count = 0;
  double min = 0, max = 0, mean = 0, stddev = 0;
  double lo = 0, hi = 0;        // histogram range (min, max)
  std::vector<int> histogram;   // `bins` equal bins over [lo, hi]
};
Summary summarize(const std::vector<double>& values, int bins = 20);

// L1 and L2 norms of f - A over the domain, weighted by rho, for a piecewise
// linear approximant A: the OPD best fits, or OVT's tangent planes T_i(x) =
// f(x_i) + grad f(x_i) . (x - x_i) on the cells of the OVT diagram.
struct ApproximationErrors {
  double l1 = 0, l2 = 0;  // l2 is the norm, not its square
};
template <int D>
ApproximationErrors opd_errors(const PowerDiagram<D>& diagram, const std::vector<LinearFit<D>>& fits,
                               const ScalarField& f, const ScalarField* rho, int quadrature_degree = 6);
template <int D>
ApproximationErrors ovt_errors(const PowerDiagram<D>& diagram, const Points<D>& generators, const ScalarField& f,
                               const ScalarField* rho, int quadrature_degree = 6);

}  // namespace opd
