// Every call the Python module makes into the opd libraries' computing API,
// one function each, so that a change of those signatures (e.g. sites and
// weights as one WeightedSites<D>, MesherOptions::threads) is adapted here
// and nowhere else. All run without the GIL; none touches Python objects.
#pragma once

#include <memory>
#include <string>

#include "opd/domain.h"
#include "opd/energy.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"
#include "opd/reference_energy.h"
#include "opd/scalar_field.h"

namespace opd::python {

// A domain of either dimension, shared (immutable once built).
struct DomainHandle {
  int dim = 2;
  std::shared_ptr<const Domain2> d2;
  std::shared_ptr<const Domain3> d3;
  std::string spec;  // how it was made: a domain spec, or a description
  template <int D>
  const Domain<D>& get() const {
    if constexpr (D == 2)
      return *d2;
    else
      return *d3;
  }
};

// Calls body(std::integral_constant<int, D>) for the domain's dimension.
template <class Body>
decltype(auto) with_dim(int dim, Body&& body) {
  if (dim == 2) return body(std::integral_constant<int, 2>{});
  return body(std::integral_constant<int, 3>{});
}

// The power diagram of (sites, weights) in `domain`; `weights` may be empty.
template <int D>
std::shared_ptr<PowerDiagram<D>> compute_diagram(const Points<D>& sites, const Eigen::VectorXd& weights,
                                                 const Domain<D>& domain, int threads);

struct EnergyRequest {
  int quadrature = EnergyOptions{}.quadrature_degree;
  int threads = 0;
  bool gradient = false;
};

// The energy of `diagram` (made from `sites`) with the working rule, plus the
// reference rule's energy and error estimate (what `opd energy` reports).
template <int D>
EnergyResult<D> compute_energy(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                               const ScalarField* rho, const EnergyRequest& request);
template <int D>
ReferenceEnergy<D> compute_reference(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                                     const ScalarField* rho, const EnergyRequest& request);

// optimal_power_diagram, from an initialization (start_sites == nullptr) or
// from given sites (and weights, possibly empty).
template <int D>
MeshResult<D> run_mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Points<D>* start_sites,
                         const Eigen::VectorXd& start_weights, const MeshProgressCallback& progress);

// Checks a start as optimal_power_diagram will (std::invalid_argument).
template <int D>
void check_mesh_start(const Domain<D>& domain, const Points<D>& sites, const Eigen::VectorXd& weights);

}  // namespace opd::python
