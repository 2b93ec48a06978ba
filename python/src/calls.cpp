#include "calls.h"

namespace opd::python {

template <int D>
std::shared_ptr<PowerDiagram<D>> compute_diagram(const Points<D>& sites, const Eigen::VectorXd& weights,
                                                 const Domain<D>& domain, int threads) {
  auto diagram = std::make_shared<PowerDiagram<D>>();
  // The options of opd_energy and `opd cells`: the same cells bit for bit.
  diagram->compute(sites, weights, domain, DiagramOptions{threads});
  return diagram;
}

template <int D>
EnergyResult<D> compute_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                               const ScalarField* rho, const EnergyRequest& request) {
  EnergyOptions options;
  options.quadrature_degree = request.quadrature;
  options.threads = request.threads;
  options.gradient = request.gradient;
  EnergyResult<D> result;
  EnergyEvaluator<D>().evaluate(diagram, sites, f, rho, options, result);
  return result;
}

template <int D>
ReferenceEnergy<D> compute_reference(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                                     const ScalarField* rho, const EnergyRequest& request) {
  return reference_energy<D>(diagram, sites, f, rho, request.threads, request.quadrature);
}

template <int D>
MeshResult<D> run_mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Points<D>* start_sites,
                         const Eigen::VectorXd& start_weights, const MeshProgressCallback& progress) {
  if (start_sites)
    return optimal_power_diagram<D>(domain, f, rho, options, WeightedSites<D>(*start_sites, start_weights), progress);
  return optimal_power_diagram<D>(domain, f, rho, options, progress);
}

template <int D>
void check_mesh_start(const Domain<D>& domain, const Points<D>& sites, const Eigen::VectorXd& weights) {
  check_start<D>(domain, WeightedSites<D>(sites, weights));
}

#define OPD_PYTHON_CALLS(D)                                                                                        \
  template std::shared_ptr<PowerDiagram<D>> compute_diagram<D>(const Points<D>&, const Eigen::VectorXd&,          \
                                                               const Domain<D>&, int);                            \
  template EnergyResult<D> compute_energy<D>(const PowerDiagram<D>&, const Points<D>&, const ScalarField&,        \
                                             const ScalarField*, const EnergyRequest&);                           \
  template ReferenceEnergy<D> compute_reference<D>(const PowerDiagram<D>&, const Points<D>&, const ScalarField&,  \
                                                   const ScalarField*, const EnergyRequest&);                     \
  template MeshResult<D> run_mesher<D>(const Domain<D>&, const ScalarField&, const ScalarField*,                  \
                                       const MesherOptions&, const Points<D>*, const Eigen::VectorXd&,          \
                                       const MeshProgressCallback&);                                             \
  template void check_mesh_start<D>(const Domain<D>&, const Points<D>&, const Eigen::VectorXd&);
OPD_PYTHON_CALLS(2)
OPD_PYTHON_CALLS(3)
#undef OPD_PYTHON_CALLS

}  // namespace opd::python
