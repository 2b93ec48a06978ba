#include "mesh_analysis.h"

namespace opd::app {

template <int D>
MeshAnalysis<D> analyze_mesh(const Points<D>& sites, const Eigen::VectorXd& weights, const Domain<D>& domain,
                             const ScalarField& f, const ScalarField* rho, int quadrature, int threads, int bins) {
  MeshAnalysis<D> a;
  // The same diagram options as opd_energy, so the energies here are the ones
  // `opd energy` computes from the written sites, bit for bit.
  a.diagram.compute(sites, weights, domain, DiagramOptions{threads, 2.0});
  EnergyOptions e;
  e.quadrature_degree = quadrature;
  e.threads = threads;
  e.gradient = false;
  EnergyResult<D> objective;
  EnergyEvaluator<D>().evaluate(a.diagram, sites, f, rho, e, objective);
  a.objective_energy = objective.energy;
  ReferenceEnergy<D> reference = reference_energy<D>(a.diagram, sites, f, rho, threads, quadrature);
  a.energy = std::move(reference.cells);
  a.reference_degree = reference.degree;
  a.energy_error = reference.error;
  a.reference_subdivision = reference.subdivision;
  a.metrics = cell_metrics<D>(a.diagram, f, rho, quadrature);
  a.errors = opd_errors<D>(a.diagram, a.energy.fit, f, rho, a.reference_degree);
  a.summaries = {{"hessian_variation", summarize(a.metrics.hessian_variation, bins)},
                 {"shape_ratio", summarize(a.metrics.shape_ratio, bins)},
                 {"modified_area", summarize(a.metrics.modified_area, bins)}};
  return a;
}

template <int D>
std::vector<CellField> MeshAnalysis<D>::cell_fields() const {
  std::vector<CellField> fields(2);
  fields[0].name = "error";
  fields[0].values.assign(energy.cell_energy.data(), energy.cell_energy.data() + energy.cell_energy.size());
  fields[1].name = D == 2 ? "area" : "volume";
  for (int i = 0; i < diagram.size(); ++i) fields[1].values.push_back(diagram.cell(i).measure);
  fields.push_back({"hessian_variation", metrics.hessian_variation});
  fields.push_back({"shape_ratio", metrics.shape_ratio});
  fields.push_back({"modified_area", metrics.modified_area});
  return fields;
}

template <int D>
nlohmann::ordered_json MeshAnalysis<D>::json() const {
  nlohmann::ordered_json out;
  out["energy"] = energy.energy;
  out["energy_quadrature_error"] = energy_error;
  out["reference_quadrature"] = reference_degree;
  out["reference_subdivision"] = reference_subdivision;
  out["objective_energy"] = objective_energy;
  out["n_cells"] = energy.n_cells;
  out["n_empty"] = energy.n_empty;
  out["l1_error"] = errors.l1;
  out["l2_error"] = errors.l2;
  for (const NamedSummary& s : summaries) {
    const Summary& h = s.summary;
    out[s.name] = {{"count", h.count}, {"min", h.min},   {"max", h.max},          {"mean", h.mean},
                   {"stddev", h.stddev}, {"lo", h.lo}, {"hi", h.hi}, {"histogram", h.histogram}};
  }
  return out;
}

template struct MeshAnalysis<2>;
template struct MeshAnalysis<3>;
template MeshAnalysis<2> analyze_mesh<2>(const Points<2>&, const Eigen::VectorXd&, const Domain<2>&,
                                         const ScalarField&, const ScalarField*, int, int, int);
template MeshAnalysis<3> analyze_mesh<3>(const Points<3>&, const Eigen::VectorXd&, const Domain<3>&,
                                         const ScalarField&, const ScalarField*, int, int, int);

}  // namespace opd::app
