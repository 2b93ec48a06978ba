#include "opd/reference_energy.h"

#include <algorithm>
#include <cmath>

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
  return out;
}

template ReferenceEnergy<2> reference_energy<2>(const PowerDiagram<2>&, const Points<2>&, const ScalarField&,
                                                const ScalarField*, int, int);
template ReferenceEnergy<3> reference_energy<3>(const PowerDiagram<3>&, const Points<3>&, const ScalarField&,
                                                const ScalarField*, int, int);

}  // namespace opd
