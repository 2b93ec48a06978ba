// Checks that turn a meaningless `opd` run into an error or a warning, and the
// resizing of a start to n sites (opd mesh --sites/--resume with -n).
#pragma once

#include <string>

#include "opd/domain.h"
#include "opd/scalar_field.h"
#include "opd/weighted_sites.h"

namespace opd::app {

// Throws std::runtime_error if `spec` (the text of option `option`, e.g.
// "--f") is a formula naming z while the domain is 2D, where z is 0. Built-in
// names are not formulas and pass.
void require_formula_in_dimension(const std::string& option, const std::string& spec, int dimension);

// Throws std::runtime_error if rho is 0 at every one of 1000 random points of
// the domain (seed fixed): the energy would be 0 whatever the sites.
template <int D>
void require_nonzero_density(const ScalarField& rho, const std::string& spec, const Domain<D>& domain);

// The warning (empty if none) for an energy whose quadrature error estimate
// exceeds 1% of it: f or rho is not smooth (a singularity, 1/x, a kink) on
// some cells, and the quadrature degree `degree` cannot integrate it.
std::string quadrature_warning(double energy, double error, int degree);

// Grows or shrinks `sites` to n sites as the Monte-Carlo moves do: a new site
// splits the cell of largest error along its long axis (in rounds of at most
// the current count, the diagram recomputed after each), and a removed site
// is the one whose cell has the smallest error (empty cells first).
template <int D>
void resize_sites(WeightedSites<D>& sites, int n, const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                  int quadrature);

}  // namespace opd::app
