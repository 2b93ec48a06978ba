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
//
// Fields smooth only below a scale (ScalarField::feature_size() > 0: an
// image's pixels, data on a mesh) are not polynomials on a cell many pixels
// wide, and the two degrees can agree by chance while both alias. For them
// the rule is also refined (EnergyOptions::subdivision): level s + 1 is
// always computed after level s, and refinement goes on while the change
// |E_(s+1) - E_s| exceeds kReferenceRelativeTolerance |E|, until the
// sub-simplices are about one feature wide (typical cell size / 2^s <=
// feature size), kMaxSubdivision, or the point budget
// (kReferencePointBudget evaluations) is reached. The energy is the finest
// level's, the error estimate the last change |E_s - E_(s-1)| (the coarser
// level's error, an upper estimate of the finer's where the levels
// converge). Smooth fields are not refined.
#pragma once

#include "opd/energy.h"

namespace opd {

constexpr int kReferenceQuadratureDegree = 10;
constexpr double kReferenceRelativeTolerance = 1e-3;
constexpr double kReferencePointBudget = 4e7;

template <int D>
struct ReferenceEnergy {
  EnergyResult<D> cells;  // energy, per-cell energies and fits at `degree`; no gradient
  int degree = 0;         // max(the working degree, kReferenceQuadratureDegree)
  // |E - E with the rule two degrees lower|: an estimate of E's quadrature
  // error (conservative where the rules converge fast).
  double error = 0;
  int subdivision = 0;  // refinement level of the rule that gave `cells` (0: none)
};

// Throws FieldError as EnergyEvaluator does (the rule's points differ from the
// working rule's, so a field that is bad somewhere may be found bad only here).
template <int D>
ReferenceEnergy<D> reference_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                                    const ScalarField* rho, int threads,
                                    int working_degree = EnergyOptions{}.quadrature_degree);

}  // namespace opd
