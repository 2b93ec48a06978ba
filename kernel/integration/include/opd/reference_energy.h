// The energy of given cells for reporting, with its quadrature error made
// negligible and estimated.
//
// The optimizer's rule (EnergyOptions, degree 4) is exact only for a quadratic
// f under a constant rho, and on optimized sites it reads low (opd mesh, seed
// 1, against degree 20): 5.5% on Fig. 1b (x^4 + y^4), 6.2% on Fig. 9b and 3.4%
// on Fig. 12b (cubic f, a density peaked at the origin), 11% on Fig. 8, where
// random sites under 12b's density are off by 0.2%. Degree 10 was within 1e-5
// (relative) of degree 20 on 1b, 9b and 12b. The sites are not worse for the
// low rule: a final polish with degree 10 moved the reference energy by
// -0.1%..+0.1% (1b, 8), runs with degree 6 ended 0.5-0.6% lower (9b, 8; 3
// seeds), within the seed-to-seed spread.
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
