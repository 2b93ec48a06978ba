// Cells that follow the metric |H| of any f, convex or not, as a power diagram.
//
// For convex f the OVT tessellation (ovt.h) is the upper envelope of f's tangent
// planes at the sites: its cells follow f's Hessian. Where f is not convex its
// tangent planes do not make such cells (a saddle's do not even contain their
// sites), so the planes are taken from a convex surrogate g instead, with
// Hessian |H| (absolute eigenvalues of f's): g's gradients G_i and values F_i at
// the sites are integrated from |H| along the edges of the diagram,
//   G_j - G_i = M_ij (x_j - x_i),  F_j - F_i = (G_i + G_j) / 2 . (x_j - x_i),
// M_ij the mean of |H| at the two sites, by least squares (|H| need not be a
// Hessian), each a sparse Laplacian solve. Both are exact when |H| is constant:
// for f = x y (|H| = I) the cells are the Voronoi cells of the sites, for a
// convex quadratic the OVT cells.
#pragma once

#include "opd/domain.h"
#include "opd/ovt.h"
#include "opd/power_diagram.h"
#include "opd/scalar_field.h"

namespace opd {

// The power sites and weights of the surrogate's tangent planes at `sites`,
// integrated along the facets of `neighbours`: a diagram with one cell per
// site whose facets connect every site to sites near it, e.g. the sites'
// Voronoi diagram. Each eigenvalue of |H| is kept at least 1e-4 times the
// sites' median largest one (cells stay bounded where f is flat) and 1e-2
// times the site's own largest (cells at most about 10:1).
template <int D>
void metric_power_diagram(const Points<D>& sites, const PowerDiagram<D>& neighbours, const ScalarField& f,
                          Points<D>& power_sites, Eigen::VectorXd& power_weights);

// Lloyd iterations (sites to the centroids of their cells) on the diagrams of
// metric_power_diagram, from `sites` (replaced by the result); (power_sites,
// power_weights) get the diagram of the result. Returns the iterations done.
template <int D>
int metric_lloyd(Points<D>& sites, const Domain<D>& domain, const ScalarField& f, const LloydOptions& options,
                 Points<D>& power_sites, Eigen::VectorXd& power_weights);

}  // namespace opd
