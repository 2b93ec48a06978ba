// L-BFGS for box constraints by projection: the two-loop recursion on the
// free variables, then a backtracking (Armijo) search along the projected
// path x(t) = clamp(x + t d). The site positions are the only bounded
// variables, and few of them sit on the box; LBFGSpp's LBFGS-B solves the
// general problem exactly (a breakpoint sort, a Cauchy point and a subspace
// minimization every iteration), which cost ~13% of a Fig. 7 run next to the
// energy evaluations.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

namespace opd {

struct ProjectedLbfgsParam {
  int history = 8;          // correction pairs kept
  double epsilon = 1e-7;    // stop when the projected gradient's max norm is below this
  int past = 3;             // stop when f fell by less than delta * max(1, |f|)
  double delta = 0;         //   over the last `past` iterations (delta 0: never)
  int max_iterations = 100;
  int max_line_search = 8;  // evaluations per line search; more throws std::runtime_error
  // No variable moves by more than this in one step (the first step of a
  // search has no curvature to scale it: along the raw gradient it can throw
  // one variable arbitrarily far).
  double max_move = std::numeric_limits<double>::infinity();
};

// Minimizes f over lower <= x <= upper (infinite bounds allowed); f(x, grad)
// returns the value and fills the gradient. x is clamped into the box first.
// Returns the iterations done; fx is f at the returned x. A line search that
// finds no decrease throws std::runtime_error (as LBFGSpp does), leaving x at
// the last accepted iterate.
template <class Function>
int projected_lbfgs(Function& f, Eigen::VectorXd& x, double& fx, const Eigen::VectorXd& lower,
                    const Eigen::VectorXd& upper, const ProjectedLbfgsParam& p) {
  const Eigen::Index n = x.size();
  x = x.cwiseMax(lower).cwiseMin(upper);
  Eigen::VectorXd g(n), trial(n), trial_g(n), d(n), q(n);
  Eigen::MatrixXd s(n, p.history), y(n, p.history);
  std::vector<double> rho(p.history), alpha(p.history), recent(std::max(1, p.past));
  int pairs = 0, newest = -1;
  fx = f(x, g);
  recent[0] = fx;
  // A variable is held if it sits on a bound and the gradient pushes it out.
  const auto held = [&](Eigen::Index i) { return (x[i] <= lower[i] && g[i] > 0) || (x[i] >= upper[i] && g[i] < 0); };
  for (int k = 0; k < p.max_iterations; ++k) {
    double projected = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double moved = std::min(upper[i], std::max(lower[i], x[i] - g[i]));
      projected = std::max(projected, std::abs(moved - x[i]));
    }
    if (projected <= p.epsilon) return k;
    for (Eigen::Index i = 0; i < n; ++i) q[i] = held(i) ? 0.0 : g[i];
    // Two-loop recursion, newest pair first.
    for (int j = 0, at = newest; j < pairs; ++j, at = (at + p.history - 1) % p.history) {
      alpha[at] = rho[at] * s.col(at).dot(q);
      q -= alpha[at] * y.col(at);
    }
    if (pairs > 0) q *= 1.0 / (rho[newest] * y.col(newest).squaredNorm());  // s.y / y.y
    for (int j = 0, at = (newest + p.history - pairs + 1) % p.history; j < pairs; ++j, at = (at + 1) % p.history) {
      const double beta = rho[at] * y.col(at).dot(q);
      q += (alpha[at] - beta) * s.col(at);
    }
    for (Eigen::Index i = 0; i < n; ++i) d[i] = held(i) ? 0.0 : -q[i];
    double slope = d.dot(g);
    if (!(slope < 0)) {  // the memory misleads: steepest descent, fresh memory
      pairs = 0;
      for (Eigen::Index i = 0; i < n; ++i) d[i] = held(i) ? 0.0 : -g[i];
      slope = d.dot(g);
      if (!(slope < 0)) return k;
    }
    // Without memory the direction has no scale: a first step of unit length.
    double step = pairs > 0 ? 1.0 : std::min(1.0, 1.0 / d.norm());
    step = std::min(step, p.max_move / d.lpNorm<Eigen::Infinity>());
    double trial_f = 0;
    bool accepted = false;
    for (int e = 0; e < p.max_line_search; ++e) {
      trial = (x + step * d).cwiseMax(lower).cwiseMin(upper);
      trial_f = f(trial, trial_g);
      const double predicted = g.dot(trial - x);  // <= 0: the projected path descends
      if (predicted == 0 && trial == x) return k;   // every free direction is blocked
      if (trial_f <= fx + 1e-4 * predicted) {
        accepted = true;
        break;
      }
      // Minimizer of the quadratic through f(0), f'(0), f(step), kept in
      // [0.1, 0.5] of the step.
      const double t = std::isfinite(trial_f) ? -slope * step * step / (2 * (trial_f - fx - slope * step)) : 0.1 * step;
      step = std::min(0.5 * step, std::max(0.1 * step, t));
    }
    if (!accepted) throw std::runtime_error("projected_lbfgs: the line search found no decrease");
    const int next = (newest + 1) % p.history;
    s.col(next) = trial - x;
    y.col(next) = trial_g - g;
    const double sy = s.col(next).dot(y.col(next));
    if (sy > 1e-12 * y.col(next).squaredNorm()) {  // keep only pairs of positive curvature
      newest = next;
      rho[newest] = 1 / sy;
      pairs = std::min(pairs + 1, p.history);
    }
    x.swap(trial);
    g.swap(trial_g);
    fx = trial_f;
    if (p.past > 0) {  // recent[i % past]: f after iteration i
      const double before = recent[(k + 1) % p.past];
      recent[(k + 1) % p.past] = fx;
      if (k + 1 >= p.past && std::abs(before - fx) <= p.delta * std::max({1.0, std::abs(fx), std::abs(before)}))
        return k + 1;
    }
  }
  return p.max_iterations;
}

}  // namespace opd
