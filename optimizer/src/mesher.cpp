// optimal_power_diagram: the run in the mean metric frame of f (or in the
// domain's own coordinates), mapped back, and its reference energy.
#include "opd/mesher.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mesher_driver.h"
#include "opd/metric_frame.h"
#include "opd/ovt.h"
#include "opd/reference_energy.h"
#include "opd/site_operations.h"

namespace opd {

// Below this aspect ratio the mean optimal cell counts as round: the frame
// would only add rounding.
constexpr double kRoundEnough = 1.05;

namespace {

// The reference energy of the returned sites in the user's domain.
template <int D>
void add_reference_energy(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                          const MesherOptions& options, MeshResult<D>& result) {
  // Cancelled: return at once (the reference rule costs several evaluations).
  if (result.sites.size() == 0 || result.cancelled) {
    result.reference_energy = result.reference_error = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const int threads = options.threads;
  PowerDiagram<D> diagram;
  diagram.compute(result.sites, domain, DiagramOptions{threads});
  const ReferenceEnergy<D> reference =
      reference_energy<D>(diagram, result.sites.positions, f, rho, threads, options.local.energy.quadrature_degree);
  result.reference_energy = reference.cells.energy;
  result.reference_error = reference.error;
}

// `start` (may be null) as the same diagram in the frame: q = B^T p, then in
// the gauge that brings its sites nearest to their cells' centroids (B^T p
// is far from B^-1 p where the frame stretches), inside the framed box.
template <int D>
Start<D> start_in_frame(const Start<D>& start, const MetricFrame<D>& frame, const Domain<D>& framed, int threads) {
  Start<D> s = start;
  diagram_to_frame<D>(frame, s.sites, s.weights);
  PowerDiagram<D> diagram;
  diagram.compute(s.sites, s.weights, framed, DiagramOptions{threads});
  Points<D> centroids = s.sites;
  for (int i = 0; i < s.sites.cols(); ++i)
    if (!diagram.cell(i).empty) centroids.col(i) = diagram.cell(i).centroid;
  align_power_diagram<D>(s.sites, s.weights, centroids);
  fit_power_diagram_in_box<D>(s.sites, s.weights, framed.bounding_box());
  return s;
}

template <int D>
MeshResult<D> mesh_in_frame(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                            const MesherOptions& options, const Start<D>* given, const MeshProgressCallback& progress) {
  if (!options.metric_frame) return run_driver<D>(domain, f, rho, options, given, progress);
  const auto start = std::chrono::steady_clock::now();
  const MetricFrame<D> frame = mean_metric_frame<D>(domain, f, rho, options.max_frame_stretch);
  if (!(frame.stretch > kRoundEnough)) return run_driver<D>(domain, f, rho, options, given, progress);
  const Domain<D> framed = domain_in_frame<D>(domain, frame);
  const FieldInFrame<D> f_framed(f, frame);
  const std::optional<FieldInFrame<D>> rho_framed = rho ? std::optional<FieldInFrame<D>>(std::in_place, *rho, frame) : std::nullopt;
  const std::optional<Start<D>> given_framed =
      given ? std::optional<Start<D>>(start_in_frame<D>(*given, frame, framed, options.threads))
            : std::nullopt;
  MeshResult<D> result;
  try {
    result = run_driver<D>(framed, f_framed, rho ? &*rho_framed : nullptr, options, given ? &*given_framed : nullptr,
                           progress);
  } catch (const FieldError& e) {  // the bad point in the user's coordinates, not the frame's
    Vec3 x = e.point;
    x.template head<D>() = frame.B * e.point.template head<D>();
    throw e.at(x);
  }
  diagram_from_frame<D>(frame, result.sites.positions, result.sites.weights);
  fit_power_diagram_in_box<D>(result.sites.positions, result.sites.weights, domain.bounding_box());
  // The same diagram up to rounding: report what the returned sites give
  // (not after a cancel, which returns at once: then the frame's values).
  if (!result.cancelled && result.sites.size() > 0) {
    EnergyOptions e = options.local.energy;
    e.gradient = false;
    e.threads = options.threads;
    const EnergyResult<D> fresh = opd_energy<D>(result.sites, domain, f, rho, e);
    result.energy = fresh.energy;
    result.n_empty = fresh.n_empty;
  }
  result.frame_stretch = frame.stretch;
  result.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

template <int D>
MeshResult<D> run_mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Start<D>* given, const MeshProgressCallback& progress) {
  options.check();
  const auto start = std::chrono::steady_clock::now();
  MeshResult<D> result = mesh_in_frame<D>(domain, f, rho, options, given, progress);
  add_reference_energy<D>(domain, f, rho, options, result);
  result.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options, const MeshProgressCallback& progress) {
  return run_mesher<D>(domain, f, rho, options, nullptr, progress);
}

template <int D>
void check_start(const Domain<D>& domain, const WeightedSites<D>& start) {
  const int n = start.size();
  const Points<D>& sites = start.positions;
  const Eigen::VectorXd& weights = start.weights;
  if (n < 1) throw std::invalid_argument("no start sites");
  if (weights.size() != 0 && weights.size() != n)
    throw std::invalid_argument(std::to_string(weights.size()) + " start weights for " + std::to_string(n) +
                                " start sites");
  const Box<D>& box = domain.bounding_box();
  for (int i = 0; i < n; ++i) {
    const std::string site = "start site " + std::to_string(i + 1) + " of " + std::to_string(n);
    if (!sites.col(i).allFinite() || (weights.size() && !std::isfinite(weights[i])))
      throw std::invalid_argument(site + " is not finite");
    if ((sites.col(i).array() < box.lo.array()).any() || (sites.col(i).array() > box.hi.array()).any()) {
      std::ostringstream at;
      for (int a = 0; a < D; ++a) at << (a ? ", " : "") << sites(a, i);
      throw std::invalid_argument(site + " (" + at.str() + ") lies outside the domain's bounding box");
    }
  }
}

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options, const WeightedSites<D>& start,
                                    const MeshProgressCallback& progress) {
  check_start<D>(domain, start);
  const int n = start.size();
  const Start<D> given{start.positions, start.weighted() ? start.weights : Eigen::VectorXd(Eigen::VectorXd::Zero(n))};
  return run_mesher<D>(domain, f, rho, options, &given, progress);
}

template MeshResult<2> optimal_power_diagram<2>(const Domain<2>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const MeshProgressCallback&);
template MeshResult<3> optimal_power_diagram<3>(const Domain<3>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const MeshProgressCallback&);
template void check_start<2>(const Domain<2>&, const WeightedSites<2>&);
template void check_start<3>(const Domain<3>&, const WeightedSites<3>&);
template MeshResult<2> optimal_power_diagram<2>(const Domain<2>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const WeightedSites<2>&,
                                                const MeshProgressCallback&);
template MeshResult<3> optimal_power_diagram<3>(const Domain<3>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const WeightedSites<3>&,
                                                const MeshProgressCallback&);

}  // namespace opd
