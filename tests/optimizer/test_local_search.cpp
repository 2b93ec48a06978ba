// The L-BFGS local search: descent, thread budgets, the remaining-decrease stop.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/local_search.h"
#include "test_support.h"

using namespace opd;
using opd::test::random_sites;

TEST_CASE("local search lowers the energy from a random start, and never raises it") {
  const auto f = make_builtin_field("aniso100");
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  Points<2> x = random_sites<2>(square, 150, 1);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(150);
  const double start = opd_energy<2>(WeightedSites<2>(x, w), square, *f, nullptr).energy;
  LocalSearchOptions o;
  const LocalSearchResult r = local_search<2>(x, w, square, *f, nullptr, o);
  CHECK(r.energy < 0.5 * start);
  CHECK(opd_energy<2>(WeightedSites<2>(x, w), square, *f, nullptr).energy == doctest::Approx(r.energy).epsilon(1e-12));
  CHECK(((x.array() >= -1) && (x.array() <= 1)).all());  // kept in the box
  // With weights, from there: lower again (or equal), never higher.
  o.optimize_weights = true;
  const LocalSearchResult rw = local_search<2>(x, w, square, *f, nullptr, o);
  CHECK(rw.energy <= r.energy);
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const auto g = make_builtin_field("fig15");
  Points<3> x3 = random_sites<3>(cube, 60, 2);
  Eigen::VectorXd w3 = Eigen::VectorXd::Zero(60);
  const double start3 = opd_energy<3>(WeightedSites<3>(x3, w3), cube, *g, nullptr).energy;
  CHECK(local_search<3>(x3, w3, cube, *g, nullptr, LocalSearchOptions{}).energy < 0.8 * start3);
}

TEST_CASE("a thread budget changing between evaluations changes nothing but the threads" * doctest::skip(!opd::test::kOpenMP)) {
  // The Monte-Carlo trials hand a stopped trial's threads to the others mid-search.
  const auto f = make_builtin_field("fig15");
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const Points<3> start = random_sites<3>(cube, 80, 5);
  LocalSearchOptions o;
  o.optimize_weights = true;
  o.max_iterations = 20;
  o.energy.threads = 1;
  Points<3> fixed = start, varied = start;
  Eigen::VectorXd w_fixed = Eigen::VectorXd::Zero(80), w_varied = w_fixed;
  const LocalSearchResult a = local_search<3>(fixed, w_fixed, cube, *f, nullptr, o);
  int asked = 0;
  o.thread_budget = [&asked] { return 1 + asked++ % 3; };
  const LocalSearchResult b = local_search<3>(varied, w_varied, cube, *f, nullptr, o);
  CHECK(asked == b.evaluations);  // asked before every evaluation
  CHECK(b.evaluations == a.evaluations);
  CHECK(b.energy == a.energy);
  CHECK((varied - fixed).cwiseAbs().maxCoeff() == 0);
  CHECK((w_varied - w_fixed).cwiseAbs().maxCoeff() == 0);
}

TEST_CASE("the remaining decrease of a geometric tail is what is left of it") {
  // E_k = E_inf + c r^k: after any k the estimate is exactly E_k - E_inf.
  const double e_inf = 2.5, c = 0.7, r = 0.9;
  const int window = 4;
  std::vector<double> best;
  for (int k = 0; k < 20; ++k) {
    best.push_back(e_inf + c * std::pow(r, k));
    const double left = remaining_decrease(best, window);
    if (k < 2 * window) {
      CHECK(left == std::numeric_limits<double>::infinity());  // too few values
    } else {
      CHECK(left == doctest::Approx(best.back() - e_inf).epsilon(1e-9));
    }
  }
  // A decrease that is not slowing down has no finite tail; a stall has none left.
  const std::vector<double> linear{10, 9, 8, 7, 6};
  CHECK(remaining_decrease(linear, 2) == std::numeric_limits<double>::infinity());
  const std::vector<double> stalled{10, 9, 8, 8, 8};
  CHECK(remaining_decrease(stalled, 2) == 0);
}

TEST_CASE("a local search with a remaining-decrease stop ends sooner, at most that fraction higher") {
  const auto f = make_builtin_field("x2y2");
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const Points<2> start = random_sites<2>(square, 200, 4);
  LocalSearchOptions o;
  o.decrease_window = 10;
  Points<2> full = start, cut = start;
  Eigen::VectorXd w_full = Eigen::VectorXd::Zero(200), w_cut = w_full;
  const LocalSearchResult a = local_search<2>(full, w_full, square, *f, nullptr, o);
  o.remaining_fraction = 1e-3;
  const LocalSearchResult b = local_search<2>(cut, w_cut, square, *f, nullptr, o);
  CHECK(b.evaluations < a.evaluations);
  CHECK(b.energy >= a.energy * (1 - 1e-12));
  CHECK(b.energy < a.energy * 1.02);  // the extrapolation is an estimate: a loose bound
}
