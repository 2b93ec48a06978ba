#include "opd/reference_energy.h"

#include <algorithm>
#include <cmath>

#include "opd/quadrature.h"

namespace opd {

template <int D>
ReferenceEnergy<D> reference_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                                    const ScalarField* rho, int threads, int working_degree) {
  ReferenceEnergy<D> out;
  out.degree = std::max(working_degree, kReferenceQuadratureDegree);
  EnergyOptions options;
  options.threads = threads;
  options.gradient = false;
  EnergyEvaluator<D> evaluator;
  options.quadrature_degree = out.degree - 2;
  EnergyResult<D> lower;
  evaluator.evaluate(diagram, sites, f, rho, options, lower);
  options.quadrature_degree = out.degree;
  evaluator.evaluate(diagram, sites, f, rho, options, out.cells);
  out.error = std::abs(out.cells.energy - lower.energy);
  double feature = 0;
  for (const ScalarField* field : {&f, rho})
    if (field && field->feature_size() > 0)
      feature = feature > 0 ? std::min(feature, field->feature_size()) : field->feature_size();
  if (!(feature > 0) || out.cells.n_cells == out.cells.n_empty) return out;
  // The typical cell size, and the levels that bring its simplices down to
  // about one feature, within the point budget (fans of about 6 simplices).
  const int cells = out.cells.n_cells - out.cells.n_empty;
  const double size = std::pow(diagram.total_measure() / cells, 1.0 / D);
  const double rule_points = (D == 2 ? triangle_rule(out.degree) : tetrahedron_rule(out.degree)).size();
  int levels = std::max(1, int(std::ceil(std::log2(size / feature))));
  while (levels > 1 && 6.0 * cells * rule_points * std::pow(D == 2 ? 4.0 : 8.0, levels) > kReferencePointBudget) --levels;
  levels = std::min(levels, kMaxSubdivision);
  for (int s = 1; s <= levels; ++s) {
    options.subdivision = s;
    EnergyResult<D> finer;
    evaluator.evaluate(diagram, sites, f, rho, options, finer);
    const double change = std::abs(finer.energy - out.cells.energy);
    out.cells = std::move(finer);
    out.subdivision = s;
    out.error = change;  // E_(s-1)'s error, an upper estimate of E_s's where the levels converge
    if (change <= kReferenceRelativeTolerance * std::abs(out.cells.energy)) break;
  }
  return out;
}

template ReferenceEnergy<2> reference_energy<2>(const PowerDiagram<2>&, const Points<2>&, const ScalarField&,
                                                const ScalarField*, int, int);
template ReferenceEnergy<3> reference_energy<3>(const PowerDiagram<3>&, const Points<3>&, const ScalarField&,
                                                const ScalarField*, int, int);

}  // namespace opd
