#include "opd/local_search.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <LBFGSB.h>

#include "opd/projected_lbfgs.h"

namespace opd {

void LocalSearchOptions::check() const {
  const auto bad = [](const char* field, double value, const char* rule) {
    std::ostringstream m;
    m << "local search option " << field << " = " << value << ": " << rule;
    throw std::invalid_argument(m.str());
  };
  if (max_iterations < 1) bad("max_iterations", max_iterations, "must be >= 1");
  if (decrease_window < 1) bad("decrease_window", decrease_window, "must be >= 1");
  if (history < 1) bad("history", history, "must be >= 1");
  if (!(max_move > 0)) bad("max_move", max_move, "must be > 0");
  if (max_line_search < 1) bad("max_line_search", max_line_search, "must be >= 1");
  if (!(relative_decrease >= 0)) bad("relative_decrease", relative_decrease, "must be >= 0");
  if (!(epsilon >= 0)) bad("epsilon", epsilon, "must be >= 0");
  if (!(remaining_fraction >= 0)) bad("remaining_fraction", remaining_fraction, "must be >= 0");
  energy.check();
}

double remaining_decrease(const std::vector<double>& best, int window) {
  const int m = int(best.size());
  if (window < 1 || m <= 2 * window) return std::numeric_limits<double>::infinity();
  const double recent = best[m - 1 - window] - best[m - 1];
  const double before = best[m - 1 - 2 * window] - best[m - 1 - window];
  if (!(recent < before)) return std::numeric_limits<double>::infinity();
  const double q = recent / before;
  return recent * q / (1 - q);
}

namespace {

constexpr int kMaxRestarts = 20;

// The objective seen by LBFGSpp: x = (positions, weights / weight_scale),
// value E / E_start. Remembers the best point it evaluated, because a failed
// line search leaves LBFGSpp's own iterate undefined.
template <int D>
struct Objective {
  Objective(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
            const LocalSearchOptions& options, int n, const Eigen::VectorXd& fixed_weights,
            double weight_scale)
      : domain(domain), f(f), rho(rho), options(options), n(n), fixed_weights(fixed_weights),
        weight_scale(weight_scale) {}
  const Domain<D>& domain;
  const ScalarField& f;
  const ScalarField* rho;
  const LocalSearchOptions& options;
  int n;
  Eigen::VectorXd fixed_weights;
  double weight_scale, energy_scale = 1;
  PowerDiagram<D> diagram;
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> result;
  Eigen::VectorXd best_x;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_after;  // best after 1, 2, ... evaluations (for remaining_fraction)
  int evaluations = 0;

  struct Stop {};  // `proceed` said no, or too little is left to gain
  double energy_at(const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
    if (evaluations > 0 && options.remaining_fraction > 0 &&
        remaining_decrease(best_after, options.decrease_window) < options.remaining_fraction * best)
      throw Stop{};
    if (evaluations > 0 && options.proceed && !options.proceed(evaluations, best)) throw Stop{};
    const Eigen::Map<const Points<D>> sites(x.data(), D, n);
    const Eigen::VectorXd weights = options.optimize_weights ? Eigen::VectorXd(weight_scale * x.tail(n)) : fixed_weights;
    EnergyOptions energy = options.energy;
    if (options.thread_budget) energy.threads = options.thread_budget();
    diagram.compute(sites, weights, domain, DiagramOptions{energy.threads});
    energy.gradient = grad != nullptr;
    evaluator.evaluate(diagram, sites, f, rho, energy, result);
    ++evaluations;
    if (grad) {
      grad->resize(x.size());
      grad->head(D * n) = Eigen::Map<const Eigen::VectorXd>(result.position_gradient.data(), D * n);
      if (options.optimize_weights) grad->tail(n) = weight_scale * result.weight_gradient;
      *grad /= energy_scale;
    }
    if (result.energy < best) {
      best = result.energy;
      best_x = x;
      if (options.snapshots)
        options.snapshots->push_back(SearchSnapshot{evaluations, best, x.head(D * n), weights});
    }
    if (options.remaining_fraction > 0) best_after.push_back(best);
    return result.energy / energy_scale;
  }
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) { return energy_at(x, &grad); }
};

}  // namespace

template <int D>
LocalSearchResult local_search(Points<D>& sites, Eigen::VectorXd& weights, const Domain<D>& domain,
                               const ScalarField& f, const ScalarField* rho,
                               const LocalSearchOptions& options) {
  options.check();
  const int n = int(sites.cols());
  if (weights.size() != n) weights = Eigen::VectorXd::Zero(n);
  // A bisector between sites a spacing h apart moves by dx / 2 when a site
  // moves by dx, and by dw / (2 h) when a weight changes by dw: the weights
  // measured in units of h move cells as much as the positions do. (w / h^2,
  // dimensionless against positions in length units, left the weight
  // directions 1 / h times too stiff: the position+weight stage crawled, each
  // search ending unconverged at its cap, Fig. 9a 6% and Fig. 8 8% higher.)
  const double spacing = std::pow(domain.measure() / n, 1.0 / D);
  Objective<D> objective(domain, f, rho, options, n, weights, spacing);
  const int variables = D * n + (options.optimize_weights ? n : 0);
  Eigen::VectorXd x(variables), lower(variables), upper(variables);
  x.head(D * n) = Eigen::Map<const Eigen::VectorXd>(sites.data(), D * n);
  const Box<D>& box = domain.bounding_box();
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) {
      lower[D * i + a] = box.lo[a];
      upper[D * i + a] = box.hi[a];
    }
  if (options.optimize_weights) {
    x.tail(n) = weights / objective.weight_scale;
    lower.tail(n).setConstant(-std::numeric_limits<double>::infinity());
    upper.tail(n).setConstant(std::numeric_limits<double>::infinity());
  }
  x = x.cwiseMax(lower).cwiseMin(upper);
  // Normalize by the starting energy, so tolerances are relative.
  const double start = objective.energy_at(x, nullptr);
  objective.energy_scale = start > 0 ? start : 1.0;

  ProjectedLbfgsParam projected;
  projected.history = options.history;
  projected.epsilon = options.epsilon;
  projected.past = options.decrease_window;
  projected.delta = options.relative_decrease;
  projected.max_line_search = options.max_line_search;
  projected.max_move = options.max_move * spacing;
  LBFGSpp::LBFGSBParam<double> param;
  param.m = options.history;
  param.epsilon = options.epsilon;
  param.epsilon_rel = 0;
  param.past = options.decrease_window;
  param.delta = options.relative_decrease;
  param.max_iterations = options.max_iterations;
  param.max_linesearch = options.max_line_search;
  LocalSearchResult out;
  // LBFGSpp gives up when a line search fails (the energy is only piecewise
  // smooth: cells appear and vanish). Restart from the best point with a fresh
  // memory while that still pays off, within the evaluation budget.
  const int budget = 2 * options.max_iterations;
  const bool lbfgsb = options.solver == Solver::lbfgsb || (options.solver == Solver::automatic && D == 3);
  double last = objective.best;
  for (int restart = 0; start > 0 && restart < kMaxRestarts && objective.evaluations < budget; ++restart) {
    param.max_iterations = projected.max_iterations = std::max(1, options.max_iterations - out.iterations);
    x = objective.best_x;
    double fx = 0;
    try {
      if (lbfgsb) {
        LBFGSpp::LBFGSBSolver<double> attempt(param);
        out.iterations += attempt.minimize(objective, x, fx, lower, upper);
      } else {
        out.iterations += projected_lbfgs(objective, x, fx, lower, upper, projected);
      }
      break;  // converged or out of iterations
    } catch (const typename Objective<D>::Stop&) {
      break;
    } catch (const std::runtime_error&) {
      out.line_search_failed = true;
    } catch (const std::logic_error&) {
      out.line_search_failed = true;
    }
    if (!(objective.best < last * (1 - options.relative_decrease))) break;
    last = objective.best;
  }
  const Eigen::VectorXd& best = objective.best_x;
  sites = Eigen::Map<const Points<D>>(best.data(), D, n);
  if (options.optimize_weights) weights = objective.weight_scale * best.tail(n);
  out.energy = objective.best;
  out.evaluations = objective.evaluations;
  return out;
}

template LocalSearchResult local_search<2>(Points<2>&, Eigen::VectorXd&, const Domain<2>&, const ScalarField&,
                                           const ScalarField*, const LocalSearchOptions&);
template LocalSearchResult local_search<3>(Points<3>&, Eigen::VectorXd&, const Domain<3>&, const ScalarField&,
                                           const ScalarField*, const LocalSearchOptions&);

}  // namespace opd
