// The paper's driver (section 5): initialization by batches with short-axis
// site insertion, then position and position+weight modified Monte-Carlo
// minimization. Every number of the paper is a parameter with its default.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "opd/local_search.h"
#include "opd/site_operations.h"

namespace opd {

struct MeshProgress {
  std::string stage;   // "init", "positions", "positions+weights", "final"
  int iteration = 0;
  double energy = 0;
  double elapsed = 0;  // seconds since the start
  int n_sites = 0;
};

// How the first n sites are placed before the Monte-Carlo stages:
// - paper:  the paper's batches with short-axis insertion (section 5.2);
// - metric: OVT Lloyd iterations (cells that already follow the Hessian of f),
//           expressed as the equivalent power diagram, then an OPD local search;
//           needs a convex f: otherwise the paper's initialization is used.
//           Best for a (near) constant Hessian; worse where the Hessian
//           degenerates (x^4 + y^4 at the origin), see bench_paper;
// - random: uniform random sites and one local search.
enum class Init { paper, metric, random };

struct MesherOptions {
  int n_sites = 1000;
  Init init = Init::paper;
  int lloyd_iterations = 100;        // metric initialization
  unsigned long long seed = 1;
  int batches = 20;                  // m: sites are added in this many batches
  double lambda = 0.2;               // local perturbation, times the short-axis length
  // Site insertion: across which principal axis a chosen cell is split. The
  // paper displaces the new site along the short axis; along the long axis
  // measures lower energies here (bench_paper), so it is the default.
  // metric_axis (the long axis in f's metric) gains on some rows and loses
  // on others (README, "--split metric").
  SplitAxis split_axis = SplitAxis::long_axis;
  double beta = 0.1;                 // weight perturbation, times the short-axis length squared
  double global_fraction = 0.01;     // sites removed / cells split by a global perturbation
  // After a rejected MCM iteration the next perturbation is this much smaller
  // (the number of global moves, lambda and beta; again after each further
  // rejection, full size after an acceptance); 1: the paper's. A stage that
  // cannot recover from the full perturbation then still makes progress:
  // Fig. 7 (cells over a x7 size range) stopped after two accepted position
  // iterations on 4 of 6 seeds, its 20 global moves too destructive for its
  // trials to catch up with the current state. 0.5 against 1 (L-BFGS-B,
  // single thread, seeds 1-6): mean energies -3.9% on Fig. 7 at 1.67x the evaluations, -0.75%
  // on 1c (+9%), -0.27% on 8 (+4%), -0.5% on 9a (+7%), -0.6% on 9b (-1%). Shrinking
  // only lambda and beta did nothing on Fig. 7 (+0.9%): the global moves are
  // what a stuck stage cannot recover from.
  double mcm_rejection_shrink = 0.5;
  int max_rejections = 3;            // MCM stops after this many rejected perturbations in a row
  // Perturbations of the same state each MCM iteration tries, searched side
  // by side, the lowest kept (if lower): 1 is the paper's chain. Caps count
  // iterations, `max_rejections` rejected perturbations (a rejected iteration
  // adds mcm_trials). Results depend on this, not on the thread count.
  int mcm_trials = 2;
  // A trial still running when another has stopped lower is stopped there
  // (mesher.cpp, search_trials): the iteration does not wait for a loser.
  bool mcm_cut_losers = true;
  // Options left kAutomatic take their dimension's value (resolved(D)). 2D
  // spends what its cheap diagrams can afford on lower energies: the MCM caps
  // 10 / 10 instead of the paper's 20 / 5 (the position+weight stage, which
  // moves the positions too, was capped still accepting on Figs 1b and 9b),
  // and trial searches that run longer (mcm_remaining_fraction 3e-4 instead of
  // 1e-3). Against 20 / 5 and 1e-3 (single thread, seeds 1-8, 2026-12-18):
  // mean energies 1b -1.6%, 1c 0.0%, 8 -1.85%, 9a -0.3%, 9b -0.8% at 1.0x (1c)
  // to 1.48x (1b) the evaluations. Caps alone with mcm_relative_decrease 1e-4
  // were cheaper (1.0-1.25x) but left 8 at -0.5%; all three tighter (1e-4 and
  // 3e-4) took Figs 8 and 9b under 50x their paper times. Caps 5 / 10: Fig. 1c
  // +0.3% (its position stage stops at the cap still accepting); 20 / 10: Fig.
  // 7 1.26x the evaluations. Against the paper's pipeline: docs/bench-notes.md.
  static constexpr int kAutomatic = -1;
  // MCM cap of the position stage: 10 in 2D, none in 3D. In 3D the
  // position+weight stage gains far more per evaluation: Fig. 12b (seeds 1-2)
  // spent 1887-2072 evaluations for 5-7% in the position stage against 973-1483
  // for 20-21% in the next. Without it (single thread, seeds 1-2): 12b
  // 0.44-0.47x the time at energies +0.15%, +0.36%; 15 0.62x at +0.3%; 12a
  // 0.87-1.0x at -2.2%, -1.5%; 10 1.0-1.1x at +0.2%, -0.9%; 11a 0.51-0.68x at
  // +1.3%, +0.4% (the one row that trades energy for time). In 2D the position
  // stage pays: without it Figs 1b, 1c, 9a and 13 ended 0.9-2% higher (seeds 1-4).
  int position_iterations = kAutomatic;
  int weight_iterations = kAutomatic;  // MCM cap, position+weight stage: 10 in 2D, the paper's 5 in 3D
  // L-BFGS iterations of the local search after each MCM perturbation (0: as
  // `local`). 100 instead of 150 took 6-11% fewer evaluations at n = 1000
  // (x^2+y^2 and 100x^2+y^2, seeds 1-6, mean energies within 0.1%) and 17% at
  // n = 10,000, but Fig. 7 (2000 sites, a wide-range quartic) ended 5% higher
  // (3109 vs 2953, 3 seeds): capped re-convergences get rejected and the stage
  // stops early. So the default is a full local search.
  int mcm_lbfgs_iterations = 0;
  // An MCM trial's local search stops once the energy fell by less than this
  // fraction of its start over the last `mcm_decrease_window` iterations (0:
  // as `local`). Trials are compared with the current state, not kept as the
  // result: the next perturbation moves every site anyway, so their
  // convergence tails (150 L-BFGS iterations, the last 100 worth 0.1-0.5%)
  // were mostly wasted. Every trial stops by the same rule, so the comparison
  // stays fair; `polish` converges the final state. 3e-4 against 1e-4
  // (single thread, seeds 1-6; Figs 7 and 14 seeds 1-4; the caps 20 / 5 and a
  // slower 2D diagram, 2026-12): evaluations -16% on
  // 1c, -4% on 8, -21% on 9a, -8% on 9b, -3% on 7, -15% on 14, mean energies
  // -1.0% (9b) to +0.25% (14). Looser is not better everywhere: 3e-3 saved
  // 21-38% on the 500-800-site rows at their energies, but the 2000-site rows,
  // whose trials still fall steadily at their cap, ended 5-6% higher (1.2e-3: 2%).
  double mcm_relative_decrease = 3e-4;
  int mcm_decrease_window = 10;
  // A trial also stops once the decrease still to come, extrapolated from its
  // last two windows (local_search.h, remaining_fraction), is below this
  // fraction of its energy (0: off). It cuts searches whose decrease slows
  // geometrically (Figs 1c, 8, 9a, 9b; 10,000 sites on 100x^2+y^2: trials of
  // 22 evaluations, the earliest it can act, at a lower final energy) and leaves
  // alone those still falling steadily at their cap (Figs 7 and 14, 2000
  // sites), which a looser relative_decrease stops too (see above). Against
  // 3e-4 alone (single thread, seeds 1-6): evaluations -29% on Fig. 1c, -37%
  // on 8, -25% on 9a, -29% on 9b, mean energies +0.6%, +0.25%, +0.2%, +0.04%;
  // Figs 7 and 14 (seeds 1-4) within their seed-to-seed spread. 3e-3: up to
  // -47%, but +1.8% on 9a.
  // Automatic: 3e-4 in 2D (see kAutomatic), 1e-3 in 3D.
  double mcm_remaining_fraction = kAutomatic;
  bool polish = true;                // a full local search (positions and weights) after the MCM stages
  // L-BFGS iterations after each intermediate batch of the initialization (0:
  // as `local`). The next batch splits and perturbs the cells anyway, so
  // converging them is wasted: 30 cuts the initialization's evaluations 4x at
  // equal final energies (bench_paper). The last batch is searched like an
  // MCM trial (mcm_relative_decrease, mcm_remaining_fraction) when a
  // Monte-Carlo stage or the polish follows (else converged): converging it
  // fully, as before, took 1.1-1.2x the time on Figs 12b and 15 at mean
  // energies 0.08% lower (seeds 1-3), and made no difference beyond the seed
  // spread in 2D (Figs 1b, 1c, 8, 9a, 9b, 13, seeds 1-6: -0.6%..+0.1%).
  int batch_lbfgs_iterations = 30;
  // Run the whole pipeline in the mean metric frame of f (metric_frame.h):
  // the same problem, in coordinates where the optimal cells are round on
  // average. Off: the paper's pipeline in the domain's own coordinates.
  bool metric_frame = true;
  double max_frame_stretch = 100;    // cap on the frame's aspect ratio
  LocalSearchOptions local;          // L-BFGS settings (optimize_weights is set per stage)
  // Called after every local search; return false to stop (the best result so
  // far is returned, with `cancelled` set).
  std::function<bool(const MeshProgress&)> progress;
  void check() const;                // throws std::invalid_argument
  // These options with every kAutomatic value replaced by the dimension's.
  MesherOptions resolved(int dimension) const;
};

const char* init_name(Init init);
Init parse_init(const std::string& name);  // throws std::invalid_argument

struct MeshStage {
  std::string name;
  double seconds = 0;
  double energy = 0;   // after the stage
  int accepted = 0, rejected = 0;
  int cut = 0;          // MCM trials stopped because another had stopped lower
  int evaluations = 0;  // energy evaluations (one power diagram each)
};

template <int D>
struct MeshResult {
  Points<D> sites;
  Eigen::VectorXd weights;
  double energy = 0;             // what the optimizer minimized: the working quadrature rule's
  // The energy with the reference rule (reference_energy.h), and an estimate
  // of its quadrature error: what to report. NaN if cancelled before any site.
  double reference_energy = 0, reference_error = 0;
  int n_empty = 0;
  bool cancelled = false;
  std::vector<MeshStage> stages;
  double total_seconds = 0;
  Init init_used = Init::paper;  // the start used (the one asked for)
  bool from_start = false;       // started from given sites (no initialization)
  double frame_stretch = 1;      // aspect ratio of the metric frame used (1: none)
};

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f,
                                    const ScalarField* rho, const MesherOptions& options);

// The same from given sites and weights instead of an initialization: a
// previous result to improve further (or to finish after a cancel), or a layout
// of one's own. `start_weights` may be empty (zeros); options.n_sites and
// options.init are ignored. The first stage is "start" (the start's cells, any
// empty one revived), then the Monte-Carlo stages and the polish. Throws what
// check_start throws.
template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f,
                                    const ScalarField* rho, const MesherOptions& options,
                                    const Points<D>& start_sites, const Eigen::VectorXd& start_weights);

// Throws std::invalid_argument for no sites, a non-finite value, a site outside
// the domain's bounding box ("start site k of n (x, y) lies outside ...", k from
// 1) or a weight count that differs from the site count (`weights` may be empty).
template <int D>
void check_start(const Domain<D>& domain, const Points<D>& sites, const Eigen::VectorXd& weights);

}  // namespace opd
