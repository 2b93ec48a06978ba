#include "mesh_analysis.h"

#include <limits>

namespace opd::app {

template <int D>
void analysis_diagram(MeshAnalysis<D>& a, const Points<D>& sites, const Eigen::VectorXd& weights,
                      const Domain<D>& domain, int threads) {
  // The same diagram options as opd_energy, so the energies here are the ones
  // `opd energy` computes from the written sites, bit for bit.
  a.diagram.compute(sites, weights, domain, DiagramOptions{threads});
}

template <int D>
MeshAnalysis<D> analyze_mesh(const Points<D>& sites, const Eigen::VectorXd& weights, const Domain<D>& domain,
                             const ScalarField& f, const ScalarField* rho, int quadrature, int threads, int bins,
                             bool reference_rule) {
  MeshAnalysis<D> a;
  analysis_diagram<D>(a, sites, weights, domain, threads);
  finish_analysis<D>(a, sites, f, rho, quadrature, threads, bins, reference_rule);
  return a;
}

template <int D>
void finish_analysis(MeshAnalysis<D>& a, const Points<D>& sites, const ScalarField& f, const ScalarField* rho,
                     int quadrature, int threads, int bins, bool reference_rule) {
  EnergyOptions e;
  e.quadrature_degree = quadrature;
  e.threads = threads;
  e.gradient = false;
  EnergyResult<D> objective;
  EnergyEvaluator<D>().evaluate(a.diagram, sites, f, rho, e, objective);
  a.objective_energy = objective.energy;
  if (reference_rule) {
    ReferenceEnergy<D> reference = reference_energy<D>(a.diagram, sites, f, rho, threads, quadrature);
    a.energy = std::move(reference.cells);
    a.reference_degree = reference.degree;
    a.energy_error = reference.error;
    a.reference_subdivision = reference.subdivision;
  } else {
    a.reference_computed = false;
    a.energy = std::move(objective);
    a.reference_degree = quadrature;
    a.energy_error = std::numeric_limits<double>::quiet_NaN();
  }
  a.metrics = cell_metrics<D>(a.diagram, f, rho, quadrature);
  if (reference_rule) {
    a.errors = opd_errors<D>(a.diagram, a.energy.fit, f, rho, a.reference_degree);
  } else {
    a.errors.l1 = a.errors.l2 = std::numeric_limits<double>::quiet_NaN();
  }
  a.summaries = {{"hessian_variation", summarize(a.metrics.hessian_variation, bins)},
                 {"shape_ratio", summarize(a.metrics.shape_ratio, bins)},
                 {"modified_area", summarize(a.metrics.modified_area, bins)}};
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
  const bool r = reference_computed;
  out["energy"] = r ? nlohmann::ordered_json(energy.energy) : nlohmann::ordered_json();
  out["energy_quadrature_error"] = r ? nlohmann::ordered_json(energy_error) : nlohmann::ordered_json();
  out["reference_quadrature"] = r ? nlohmann::ordered_json(reference_degree) : nlohmann::ordered_json();
  out["reference_subdivision"] = r ? nlohmann::ordered_json(reference_subdivision) : nlohmann::ordered_json();
  out["objective_energy"] = objective_energy;
  out["n_cells"] = energy.n_cells;
  out["n_empty"] = energy.n_empty;
  out["l1_error"] = r ? nlohmann::ordered_json(errors.l1) : nlohmann::ordered_json();
  out["l2_error"] = r ? nlohmann::ordered_json(errors.l2) : nlohmann::ordered_json();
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
                                         const ScalarField&, const ScalarField*, int, int, int, bool);
template MeshAnalysis<3> analyze_mesh<3>(const Points<3>&, const Eigen::VectorXd&, const Domain<3>&,
                                         const ScalarField&, const ScalarField*, int, int, int, bool);
template void analysis_diagram<2>(MeshAnalysis<2>&, const Points<2>&, const Eigen::VectorXd&, const Domain<2>&, int);
template void analysis_diagram<3>(MeshAnalysis<3>&, const Points<3>&, const Eigen::VectorXd&, const Domain<3>&, int);
template void finish_analysis<2>(MeshAnalysis<2>&, const Points<2>&, const ScalarField&, const ScalarField*, int, int,
                                 int, bool);
template void finish_analysis<3>(MeshAnalysis<3>&, const Points<3>&, const ScalarField&, const ScalarField*, int, int,
                                 int, bool);

}  // namespace opd::app
