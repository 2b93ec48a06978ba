// L-BFGS local search of the OPD energy over site positions (and weights).
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "opd/domain.h"
#include "opd/energy.h"
#include "opd/scalar_field.h"

namespace opd {

// The best point of a local search at some moment (see LocalSearchOptions::snapshots).
struct SearchSnapshot {
  int evaluations = 0;             // evaluations done when this point was the best
  double energy = 0;
  Eigen::VectorXd positions, weights;  // positions column-major (D per site)
};

// projected: L-BFGS with a projection onto the domain's box (cheaper per
// iteration than L-BFGS-B); lbfgsb: LBFGSpp's L-BFGS-B; automatic: projected
// in 2D, lbfgsb in 3D (the measurements behind the choice: docs/optimizer.md,
// "Local search").
enum class Solver { automatic, projected, lbfgsb };

struct LocalSearchOptions {
  bool optimize_weights = false;
  Solver solver = Solver::automatic;
  int max_iterations = 150;
  int history = 8;                 // L-BFGS memory
  // Stop when the energy dropped by less than `relative_decrease` times the
  // starting energy over the last `decrease_window` iterations, or the
  // projected gradient of E / E_start is below `epsilon`.
  double relative_decrease = 1e-7;
  int decrease_window = 3;
  // Also stop once the decrease still to come, extrapolated as a geometric
  // tail from the last two windows of `decrease_window` evaluations (see
  // remaining_decrease), is below this fraction of the best energy (0: off).
  // Unlike `relative_decrease` it lets a search go on whose decrease is not
  // slowing down, however small each window's decrease.
  double remaining_fraction = 0;
  double epsilon = 1e-7;
  // Energy evaluations per line search (a Wolfe step is usually found in 1-3;
  // those that fail, at kinks where cells change neighbours, fail anyway).
  int max_line_search = 8;
  // Solver::projected: no step moves a site (or a weight / h) by more than
  // this many mean site spacings h.
  double max_move = 0.25;
  EnergyOptions energy;
  // If set, asked before every evaluation after the first with the
  // evaluations done and the lowest energy seen: false ends the search there
  // (its result is the best point seen). The Monte-Carlo trials use it to
  // stop a losing trial.
  std::function<bool(int evaluations, double best)> proceed;
  // If set, asked before every evaluation for the threads to use in place of
  // energy.threads (results do not depend on it): a Monte-Carlo trial gets
  // the threads of those that stopped.
  std::function<int()> thread_budget;
  // If set, gets the best point each time it improves (Monte-Carlo trials on
  // one thread roll a trial back to where the concurrent run stopped it).
  std::vector<SearchSnapshot>* snapshots = nullptr;
  void check() const;              // throws std::invalid_argument
};

struct LocalSearchResult {
  double energy = 0;
  // L-BFGS iterations of the attempts that returned; an attempt ended by an
  // exception (a failed line search, `proceed`, remaining_fraction) adds none:
  // LBFGSpp does not report its count then. `evaluations` counts every one.
  int iterations = 0;
  int evaluations = 0;
  bool line_search_failed = false;  // stopped by LBFGSpp; the best point seen is kept
};

// The decrease still to come after best[m-1] if the search goes on as over
// its last 2 * window values: the last window fell by `recent`, the one
// before by `before`; a geometric sequence with ratio q = recent / before per
// window has recent * q / (1 - q) left. Infinity while the decrease is not
// slowing down (or fewer than 2 * window + 1 values).
double remaining_decrease(const std::vector<double>& best, int window);

// Minimizes E over the positions (kept in the domain's bounding box) and, if
// asked, the weights. Weights are optimized as w / h with h the mean site
// spacing, so both kinds of variables move the cells alike (see the .cpp). `sites` and
// `weights` are replaced by the best point evaluated.
template <int D>
LocalSearchResult local_search(Points<D>& sites, Eigen::VectorXd& weights, const Domain<D>& domain,
                               const ScalarField& f, const ScalarField* rho,
                               const LocalSearchOptions& options);

}  // namespace opd
