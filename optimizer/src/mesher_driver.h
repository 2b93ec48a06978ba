// The driver of one optimal_power_diagram run in the coordinates it is given
// (the metric frame's, when mesher.cpp maps the problem there).
#pragma once

#include "opd/mesher.h"

namespace opd {

// Given sites and weights to start from (in the coordinates the driver runs in).
template <int D>
struct Start {
  Points<D> sites;
  Eigen::VectorXd weights;  // one per site
};

// The stages of section 5 on (domain, f, rho): from `start` if not null, else
// from options.init. `options` need not be resolved. Throws FieldError.
template <int D>
MeshResult<D> run_driver(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Start<D>* start, const MeshProgressCallback& progress);

}  // namespace opd
