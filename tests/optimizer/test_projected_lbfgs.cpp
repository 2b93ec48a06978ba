// projected_lbfgs against closed-form minimizers: an ill-conditioned
// quadratic, a separable quadratic whose minimizer lies partly outside the box
// (the solution is the clamped one), and Rosenbrock's valley.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <algorithm>
#include <stdexcept>
#include <vector>

#include "opd/projected_lbfgs.h"

using opd::ProjectedLbfgsParam;
using opd::projected_lbfgs;

namespace {

// f = sum_i a_i (x_i - c_i)^2 / 2, counting its evaluations.
struct Separable {
  Eigen::VectorXd a, c;
  int evaluations = 0;
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    ++evaluations;
    g = a.cwiseProduct(x - c);
    return 0.5 * (x - c).dot(g);
  }
};

const double inf = std::numeric_limits<double>::infinity();

}  // namespace

TEST_CASE("projected L-BFGS finds an ill-conditioned quadratic's minimizer") {
  const int n = 40;
  Separable f;
  f.a.resize(n);
  f.c.resize(n);
  for (int i = 0; i < n; ++i) {
    f.a[i] = std::pow(1000.0, double(i) / (n - 1));  // condition number 1000
    f.c[i] = std::sin(1.0 + i);
  }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), lower = Eigen::VectorXd::Constant(n, -inf),
                  upper = Eigen::VectorXd::Constant(n, inf);
  ProjectedLbfgsParam p;
  p.epsilon = 1e-10;
  p.max_iterations = 500;
  double fx = 0;
  const int iterations = projected_lbfgs(f, x, fx, lower, upper, p);
  CHECK(iterations < p.max_iterations);
  CHECK((x - f.c).lpNorm<Eigen::Infinity>() < 1e-9);
  CHECK(fx < 1e-16);
  CHECK(f.evaluations < 2 * iterations + 5);  // unit steps are accepted: few backtracks
}

TEST_CASE("projected L-BFGS on a box: the minimizer is the clamped one") {
  const int n = 30;
  Separable f;
  f.a.resize(n);
  f.c.resize(n);
  Eigen::VectorXd lower(n), upper(n);
  for (int i = 0; i < n; ++i) {
    f.a[i] = 1 + i % 7;
    f.c[i] = 2 * std::cos(3.0 * i);  // in [-2, 2]: about half outside [-1, 1]
    lower[i] = -1;
    upper[i] = i % 5 == 0 ? inf : 1;  // some variables unbounded above
  }
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 5.0);  // outside: clamped first
  ProjectedLbfgsParam p;
  p.epsilon = 1e-12;
  p.max_iterations = 300;
  double fx = 0;
  projected_lbfgs(f, x, fx, lower, upper, p);
  const Eigen::VectorXd expected = f.c.cwiseMax(lower).cwiseMin(upper);
  CHECK((x - expected).lpNorm<Eigen::Infinity>() < 1e-10);
  CHECK(x.minCoeff() >= -1);
  int on_bound = 0;
  for (int i = 0; i < n; ++i) on_bound += x[i] == lower[i] || x[i] == upper[i];
  CHECK(on_bound >= 10);  // the test does exercise the bounds
}

TEST_CASE("projected L-BFGS follows Rosenbrock's valley to (1, 1)") {
  auto rosenbrock = [](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    const double a = 1 - x[0], b = x[1] - x[0] * x[0];
    g.resize(2);
    g[0] = -2 * a - 400 * x[0] * b;
    g[1] = 200 * b;
    return a * a + 100 * b * b;
  };
  Eigen::VectorXd x(2), lower = Eigen::VectorXd::Constant(2, -5), upper = Eigen::VectorXd::Constant(2, 5);
  x << -1.2, 1;
  ProjectedLbfgsParam p;
  p.epsilon = 1e-10;
  p.max_iterations = 1000;
  p.max_line_search = 20;
  double fx = 0;
  projected_lbfgs(rosenbrock, x, fx, lower, upper, p);
  CHECK(std::abs(x[0] - 1) < 1e-6);
  CHECK(std::abs(x[1] - 1) < 1e-6);
}

TEST_CASE("projected L-BFGS stops on a small decrease, and throws when no step descends") {
  Separable f;
  f.a = Eigen::VectorXd::Constant(3, 1.0);
  f.c = Eigen::VectorXd::Zero(3);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(3, 1.0), lower = Eigen::VectorXd::Constant(3, -inf),
                  upper = Eigen::VectorXd::Constant(3, inf);
  ProjectedLbfgsParam p;
  p.epsilon = 0;
  p.past = 2;
  p.delta = 1e-3;
  double fx = 0;
  const int iterations = projected_lbfgs(f, x, fx, lower, upper, p);
  CHECK(iterations < p.max_iterations);
  CHECK(fx < 1e-3);

  // A gradient of the wrong sign: every step it proposes goes uphill.
  auto wrong = [](const Eigen::VectorXd& y, Eigen::VectorXd& g) {
    g = -y;
    return 0.5 * y.squaredNorm();
  };
  x = Eigen::VectorXd::Constant(3, 1.0);
  CHECK_THROWS_AS(projected_lbfgs(wrong, x, fx, lower, upper, ProjectedLbfgsParam{}), std::runtime_error);
  CHECK(x == Eigen::VectorXd::Constant(3, 1.0));  // left at the last accepted iterate
}

TEST_CASE("projected L-BFGS never moves a variable by more than max_move in one step") {
  Separable f;
  f.a = Eigen::VectorXd::LinSpaced(6, 1.0, 50.0);
  f.c = Eigen::VectorXd::LinSpaced(6, -3.0, 4.0);
  std::vector<Eigen::VectorXd> evaluated;
  auto recorded = [&](const Eigen::VectorXd& y, Eigen::VectorXd& g) {
    evaluated.push_back(y);
    return f(y, g);
  };
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6), lower = Eigen::VectorXd::Constant(6, -inf),
                  upper = Eigen::VectorXd::Constant(6, inf);
  ProjectedLbfgsParam p;
  p.max_move = 0.1;
  p.epsilon = 1e-10;
  p.max_iterations = 1000;
  double fx = 0;
  projected_lbfgs(recorded, x, fx, lower, upper, p);
  CHECK((x - f.c).lpNorm<Eigen::Infinity>() < 1e-8);
  // Every point is tried from an earlier one (its step's start) at most max_move away.
  bool within = true;
  for (std::size_t k = 1; k < evaluated.size(); ++k) {
    double nearest = inf;
    for (std::size_t j = 0; j < k; ++j) nearest = std::min(nearest, (evaluated[k] - evaluated[j]).lpNorm<Eigen::Infinity>());
    within = within && nearest <= p.max_move * (1 + 1e-12);
  }
  CHECK(within);
  CHECK(evaluated.size() >= 40);  // 4 units away at 0.1 per step
}
