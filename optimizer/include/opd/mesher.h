// The paper's driver (section 5): an initialization by batches with site
// insertion, then position and position+weight modified Monte-Carlo
// minimization, then a polish. Every number of the paper is a parameter here
// with its default; where this library's defaults differ from the paper's,
// the field says so, and docs/optimizer.md gives the measurements behind it.
//
// Contract of optimal_power_diagram:
// - Deterministic: the result depends on the inputs and options (seed
//   included), never on the thread count or timing.
// - The objective never rises from stage to stage (each stage keeps its best).
// - Thread safety: concurrent calls are safe (each has its own state); f and
//   rho must be safe to evaluate concurrently (every ScalarField is).
// - Errors: std::invalid_argument for bad options or start sites (the message
//   names the field and the value), FieldError (energy.h) if f or rho is not
//   finite, or rho negative, at a quadrature point.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "opd/local_search.h"
#include "opd/site_operations.h"
#include "opd/weighted_sites.h"

namespace opd {

// What a progress callback sees after every local search.
struct MeshProgress {
  std::string stage;   // "start", "init", "positions", "positions+weights", "polish"
  int iteration = 0;   // within the stage
  double energy = 0;   // the stage's best so far (working quadrature rule)
  double elapsed = 0;  // seconds since the run started
  int n_sites = 0;
};
// Return false to cancel: the best result so far is returned, `cancelled` set.
using MeshProgressCallback = std::function<bool(const MeshProgress&)>;

// How the first n sites are placed before the Monte-Carlo stages:
// - paper:  the paper's batches with site insertion (section 5.2);
// - metric: OVT Lloyd iterations (cells that already follow the Hessian of f),
//           as the equivalent power diagram, then an OPD local search; needs a
//           convex f (otherwise the paper's initialization is used);
// - random: uniform random sites and one local search.
enum class Init { paper, metric, random };

// The modified Monte-Carlo minimization (section 5.3-5.4). Fields left empty
// (std::nullopt) take their dimension's default, see MesherOptions::resolved.
struct MonteCarloOptions {
  // Iteration caps of the two stages. Paper: 20 / 5. Defaults: 10 / 10 in 2D,
  // none (0: the stage is skipped) / 5 in 3D.
  std::optional<int> position_iterations;
  std::optional<int> weight_iterations;
  int max_rejections = 3;        // a stage stops after this many rejected perturbations in a row (paper: 3)
  // Perturbations of one state tried per iteration, searched side by side,
  // the lowest kept if lower (paper: 1). Results depend on this, not on threads.
  int trials = 2;
  bool cut_losers = true;        // stop a trial once another stopped lower
  // After a rejected iteration the next perturbation is this much smaller
  // (full size again after an acceptance); 1 is the paper's. In (0, 1].
  double rejection_shrink = 0.5;
  int lbfgs_iterations = 0;      // L-BFGS cap of a trial's search (0: local.max_iterations)
  // A trial's search stops once the energy fell by less than this fraction
  // over the last `decrease_window` iterations (0: as `local`), ...
  double relative_decrease = 3e-4;
  int decrease_window = 10;
  // ... or once the decrease still to come, extrapolated from its last two
  // windows, is below this fraction of its energy (0: off). Defaults: 3e-4
  // in 2D, 1e-3 in 3D.
  std::optional<double> remaining_fraction;
};

struct MesherOptions {
  int n_sites = 1000;
  unsigned long long seed = 1;
  // Threads of the whole run; 0: OpenMP's default (at most one per few
  // hundred cells). The result does not depend on it.
  int threads = 0;
  Init init = Init::paper;
  int lloyd_iterations = 100;        // metric initialization
  int batches = 20;                  // m: sites are added in this many batches (paper: 20)
  // L-BFGS iterations after each intermediate batch (0: as `local`); the last
  // batch is searched like an MCM trial when a stage follows, else converged.
  int batch_lbfgs_iterations = 30;
  double lambda = 0.2;               // local perturbation, times the short-axis length (paper: 0.2)
  double beta = 0.1;                 // weight perturbation, times the short-axis length squared (paper: 0.1)
  double global_fraction = 0.01;     // sites removed / cells split per global perturbation (paper: 0.01), in [0, 0.5)
  // Across which principal axis a chosen cell is split; the paper's is the
  // short axis, the default the long one (lower energies, docs/optimizer.md).
  SplitAxis split_axis = SplitAxis::long_axis;
  MonteCarloOptions mcm;
  bool polish = true;                // a full local search (positions and weights) at the end
  // Run in the mean metric frame of f (metric_frame.h): the same problem in
  // coordinates where the optimal cells are round on average. Off: the
  // paper's pipeline in the domain's own coordinates.
  bool metric_frame = true;
  double max_frame_stretch = 100;    // cap on the frame's aspect ratio, >= 1
  // L-BFGS settings of every local search. Its optimize_weights is set per
  // stage and its energy.threads must stay 0: use `threads`.
  LocalSearchOptions local;

  // Throws std::invalid_argument naming the first bad field and its value.
  void check() const;
  // These options with every empty optional set to the dimension's default.
  MesherOptions resolved(int dimension) const;
};

const char* init_name(Init init);
Init parse_init(const std::string& name);  // throws std::invalid_argument

struct MeshStage {
  std::string name;
  double seconds = 0;
  double energy = 0;    // after the stage
  int accepted = 0, rejected = 0;
  int cut = 0;          // MCM trials stopped because another had stopped lower
  int evaluations = 0;  // energy evaluations (one power diagram each)
};

template <int D>
struct MeshResult {
  // The optimized sites and weights, in the domain's coordinates, numbered
  // along a space-filling curve (the run renumbers them as it goes: not a
  // given start's order).
  WeightedSites<D> sites;
  double energy = 0;             // what the optimizer minimized: the working quadrature rule's (after a cancel: as the optimizer last evaluated it, equal up to rounding)
  // The energy with the reference rule (reference_energy.h) and an estimate of
  // its quadrature error: what to report. NaN if cancelled (it costs several
  // evaluations; a cancelled run returns without it).
  double reference_energy = 0, reference_error = 0;
  int n_empty = 0;
  bool cancelled = false;
  std::vector<MeshStage> stages;
  double total_seconds = 0;
  Init init_used = Init::paper;  // the initialization used (the one asked for, or paper)
  bool from_start = false;       // started from given sites (no initialization)
  double frame_stretch = 1;      // aspect ratio of the metric frame used (1: none)
};

// rho == nullptr means rho = 1. `progress` (may be empty) is called on the
// calling thread after every local search and, at most every 0.05 s, between
// the energy evaluations of a search (then with the stage, iteration and
// energy of the last call after a search): returning false there cancels the
// run within one energy evaluation, the result being the best state so far.
template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options, const MeshProgressCallback& progress = {});

// The same from given sites instead of an initialization: a previous result
// to improve further (or to finish after a cancel), or a layout of one's own
// (weights may be empty: zeros). options.n_sites and options.init are
// ignored. The first stage is "start" (the start's cells, any empty one
// revived), then the Monte-Carlo stages and the polish. Throws what
// check_start throws.
template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options, const WeightedSites<D>& start,
                                    const MeshProgressCallback& progress = {});

// Throws std::invalid_argument for no sites, a non-finite value, a site
// outside the domain's bounding box ("start site k of n (x, y) lies outside
// ...", k from 1) or a weight count that differs from the site count.
template <int D>
void check_start(const Domain<D>& domain, const WeightedSites<D>& start);

}  // namespace opd
