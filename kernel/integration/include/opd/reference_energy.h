// The energy of given cells for reporting, with its quadrature error made
// negligible and estimated.
//
// The optimizer's rule (EnergyOptions, degree 4) is exact only for a quadratic
// f under a constant rho; the energy a user is shown is computed again with a
// rule of degree kReferenceQuadratureDegree (or the working degree if higher),
// together with an estimate of its own error. Why degree 10, and how low the
// working rule reads on optimized sites: docs/optimizer.md ("Quadrature").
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
