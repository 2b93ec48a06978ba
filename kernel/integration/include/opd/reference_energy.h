// The energy of given cells for reporting, with its quadrature error made
// negligible and estimated.
//
// The optimizer's rule (EnergyOptions, degree 4) is exact only for a quadratic
// f under a constant rho; the energy a user is shown is computed again with a
// rule of degree kReferenceQuadratureDegree (or the working degree if higher),
// together with an estimate of its own error. Why degree 10, and how low the
// working rule reads on optimized sites: docs/optimizer.md ("Quadrature").
#pragma once

#include "opd/energy.h"

namespace opd {

constexpr int kReferenceQuadratureDegree = 10;

template <int D>
struct ReferenceEnergy {
  EnergyResult<D> cells;  // energy, per-cell energies and fits at `degree`; no gradient
  int degree = 0;         // max(the working degree, kReferenceQuadratureDegree)
  // |E - E with the rule two degrees lower|: an estimate of E's quadrature
  // error (conservative where the rules converge fast).
  double error = 0;
};

// Throws FieldError as EnergyEvaluator does (the rule's points differ from the
// working rule's, so a field that is bad somewhere may be found bad only here).
template <int D>
ReferenceEnergy<D> reference_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                                    const ScalarField* rho, int threads,
                                    int working_degree = EnergyOptions{}.quadrature_degree);

}  // namespace opd
