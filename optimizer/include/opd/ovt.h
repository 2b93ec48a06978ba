// Optimal Voronoi tessellations (Budninskiy et al. 2016), the baseline of the
// paper's comparisons, and CVT as its special case f = |x|^2.
//
// For convex f, the OVT cells of sites x_i are the power diagram of
//   p_i = grad f(x_i) / 2,  w_i = |grad f(x_i)|^2 / 4 + f(x_i) - grad f(x_i) . x_i
// (the projection of the upper envelope of the tangent planes T_i), and the
// OVT energy is sum_i integral over V_i of (f - T_i). Its Lloyd step moves each
// x_i to the centroid of its cell (the minimizer of integral (f - T_i) over x_i
// when the Hessian is invertible).
#pragma once

#include <functional>

#include "opd/domain.h"
#include "opd/power_diagram.h"
#include "opd/scalar_field.h"

namespace opd {

// The power sites and weights whose diagram is the OVT tessellation of `sites`.
template <int D>
void ovt_power_diagram(const Points<D>& sites, const ScalarField& f, Points<D>& power_sites,
                       Eigen::VectorXd& power_weights);

// The OVT energy sum_i integral over V_i of (f - T_i), with the cells of `diagram`
// (the OVT power diagram of `sites`).
template <int D>
double ovt_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                  int quadrature_degree = 4);

struct LloydOptions {
  int iterations = 100;
  double tolerance = 1e-10;  // stop when no site moves more than this times the domain size
  int threads = 0;
  // Asked before each iteration (on the calling thread); false stops the
  // iterations there, the sites as the last finished iteration left them
  // (e.g. a cancel). Empty: always go on.
  std::function<bool()> proceed;
};

// Lloyd iterations from `sites` (replaced by the result): each builds the
// power diagram `diagram_of(sites, power_sites, power_weights)` gives (in the
// gauge of align_power_diagram) and moves the site of every non-empty cell to
// its centroid. Returns the number of iterations done.
template <int D>
using DiagramOfSites = std::function<void(const Points<D>&, Points<D>&, Eigen::VectorXd&)>;
template <int D>
int lloyd(Points<D>& sites, const Domain<D>& domain, const LloydOptions& options,
          const DiagramOfSites<D>& diagram_of);

// Lloyd iterations of OVT from `sites` (replaced by the result). Returns the
// number of iterations done. f must be convex (with f = |x|^2 this is CVT).
template <int D>
int ovt_lloyd(Points<D>& sites, const Domain<D>& domain, const ScalarField& f, const LloydOptions& options);

// Rewrites (sites, weights) so the sites lie in `box` without changing the
// power diagram: cells depend only on the affine functions
// x -> -2 x . p_i + |p_i|^2 - w_i, which may be scaled by lambda > 0 and shifted
// by a common affine function, i.e. p -> lambda p + t with matching weights.
template <int D>
void fit_power_diagram_in_box(Points<D>& sites, Eigen::VectorXd& weights, const Box<D>& box);

// The same kind of rewrite, with the lambda and t that bring the sites
// nearest to `targets` (least squares), e.g. to the centroids of their cells.
// An OVT diagram's sites are grad f / 2, far from their cells wherever that
// scale differs from the cells' (and perturbations sized by the cells then
// move them far more than meant). Unchanged if no lambda > 0 does better.
template <int D>
void align_power_diagram(Points<D>& sites, Eigen::VectorXd& weights, const Points<D>& targets);

// The mean distance from sites[i] to targets[i] (e.g. its cell's centroid), in
// mean site spacings (domain measure / n)^(1/D).
template <int D>
double mean_site_offset(const Points<D>& sites, const Points<D>& targets, const Domain<D>& domain);

// True if f's Hessian has no eigenvalue below -tolerance * (its largest |eigenvalue|)
// at the quadrature points of the diagram's cells.
template <int D>
bool is_convex_on(const PowerDiagram<D>& diagram, const ScalarField& f, double tolerance = 1e-9);

}  // namespace opd
