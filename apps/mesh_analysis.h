// Everything the commands report about a finished mesh: its cells, the OPD
// energy and fits, the paper's quality measures with their histograms and the
// L1 / L2 errors of the fitted function. Shared by `opd mesh` and `opd metrics`.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "cell_fields.h"
#include "opd/energy.h"
#include "opd/metrics.h"
#include "opd/reference_energy.h"
#include "svg_histograms.h"

namespace opd::app {

template <int D>
struct MeshAnalysis {
  PowerDiagram<D> diagram;
  // Energies, per-cell values and fits with the reference rule
  // (reference_energy.h): what is reported and drawn. No gradient.
  EnergyResult<D> energy;
  int reference_degree = 0;
  double energy_error = 0;      // estimate of energy.energy's quadrature error
  int reference_subdivision = 0;  // refinement level of the reference rule (data fields)
  double objective_energy = 0;  // with the working rule: what the optimizer minimized
  // False after a cancel (analyze_mesh's `reference` false): `energy` is then the
  // working rule's (reference_degree the working degree), energy_error and the
  // L1 / L2 errors were not computed (NaN).
  bool reference_computed = true;
  CellMetrics metrics;
  ApproximationErrors errors;
  std::vector<NamedSummary> summaries;  // hessian_variation, shape_ratio, modified_area

  // Per-cell data for the VTU file: error, area / volume and the three measures.
  std::vector<CellField> cell_fields() const;
  // {"energy", "energy_quadrature_error", "reference_quadrature", "objective_energy",
  //  "n_cells", "n_empty", "l1_error", "l2_error", "histogram_bins",
  //  (without the reference rule: energy, energy_quadrature_error, reference_quadrature,
  //  reference_subdivision, l1_error and l2_error null)
  //  "hessian_variation": {count, min, max, mean, stddev, lo, hi, histogram}, ...}
  nlohmann::ordered_json json() const;
};

// `quadrature`: the working degree (the optimizer's); the reference rule is
// at least that. `reference` false (a cancelled run, which must exit at once):
// no reference rule and no L1 / L2 errors (several evaluations of the rule of
// degree 10, refined for data fields); the cells' energies and fits are the
// working rule's.
template <int D>
MeshAnalysis<D> analyze_mesh(const Points<D>& sites, const Eigen::VectorXd& weights, const Domain<D>& domain,
                             const ScalarField& f, const ScalarField* rho, int quadrature, int threads,
                             int bins = 20, bool reference = true);

// The same in two steps, for work that needs only the diagram (e.g. the
// conforming mesh) to run beside the rest: analysis_diagram computes
// a.diagram; finish_analysis the rest, reading a.diagram only.
template <int D>
void analysis_diagram(MeshAnalysis<D>& a, const Points<D>& sites, const Eigen::VectorXd& weights,
                      const Domain<D>& domain, int threads);
template <int D>
void finish_analysis(MeshAnalysis<D>& a, const Points<D>& sites, const ScalarField& f, const ScalarField* rho,
                     int quadrature, int threads, int bins = 20, bool reference = true);

}  // namespace opd::app
