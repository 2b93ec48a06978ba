// The paper's driver (mesher.h): stages, determinism, cancellation, MCM trials, options.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/field_factory.h"
#include "opd/mesher.h"
#include "test_support.h"

using namespace opd;
using opd::test::kSanitized;

namespace {

// Energy of a hexagonal lattice filling [-1,1]^2 with about n sites: a
// reference arrangement for f = x^2 + y^2, independent of the optimizer.
double hexagonal_reference(int n, const ScalarField& f) {
  const double a = std::sqrt(4.0 / (n * std::sqrt(0.75)));  // area per site a^2 sqrt(3)/2 = 4/n
  std::vector<Vec2> p;
  for (int row = 0; -1 + (row + 0.5) * a * std::sqrt(0.75) < 1; ++row)
    for (int col = 0; -1 + (col + 0.25 + 0.5 * (row % 2)) * a < 1; ++col)
      p.emplace_back(-1 + (col + 0.25 + 0.5 * (row % 2)) * a, -1 + (row + 0.5) * a * std::sqrt(0.75));
  Points<2> x(2, p.size());
  for (std::size_t i = 0; i < p.size(); ++i) x.col(i) = p[i];
  return opd_energy<2>(WeightedSites<2>(x, Eigen::VectorXd()), Domain2::box(Vec2(-1, -1), Vec2(1, 1)), f, nullptr).energy *
         (double(p.size()) / n) * (double(p.size()) / n);  // E ~ n^-2 for this f: rescale to n sites
}

}  // namespace

namespace {
MesherOptions short_schedule(int n_sites, int position_iterations) {
  MesherOptions o;
  o.n_sites = n_sites;
  o.mcm.position_iterations = position_iterations;
  o.mcm.weight_iterations = 2;
  o.local.max_iterations = 60;
  return o;
}
}  // namespace

TEST_CASE("the driver: stage energies never rise, deterministic across thread counts, cancellable") {
  const auto aniso = make_builtin_field("aniso100");
  const auto quartic = make_builtin_field("x4y4");  // a metric that varies: --split metric differs from long
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  struct Variant {
    Init init;
    SplitAxis split;
    const ScalarField* f;
  };
  for (const Variant& v : {Variant{Init::paper, SplitAxis::long_axis, aniso.get()},
                           Variant{Init::metric, SplitAxis::long_axis, aniso.get()},
                           Variant{Init::paper, SplitAxis::metric_axis, quartic.get()}}) {
    const ScalarField* f = v.f;
    MesherOptions o = short_schedule(80, 3);
    o.init = v.init;
    o.split_axis = v.split;
    std::vector<MeshProgress> trace;
    const MeshProgressCallback progress = [&](const MeshProgress& p) {
      trace.push_back(p);
      return true;
    };
    o.threads = 1;
    const MeshResult<2> one = optimal_power_diagram<2>(square, *f, nullptr, o, progress);
    // Accepted MCM steps only: within the MCM stages the current energy never rises.
    for (std::size_t k = 1; k < trace.size(); ++k)
      if (trace[k].stage != "init" && trace[k].stage == trace[k - 1].stage)
        CHECK(trace[k].energy <= trace[k - 1].energy);
    REQUIRE(one.stages.size() == 4);
    CHECK(one.stages[3].name == "polish");
    for (int k = 1; k < 4; ++k) CHECK(one.stages[k].energy <= one.stages[k - 1].energy);
    // The returned numbers describe the returned sites (a fresh evaluation).
    const EnergyResult<2> fresh = opd_energy<2>(one.sites, square, *f, nullptr);
    CHECK(one.n_empty == fresh.n_empty);
    CHECK(fresh.n_empty == 0);
    CHECK(one.sites.size() == 80);
    CHECK(one.energy == doctest::Approx(fresh.energy).epsilon(1e-12));
    o.threads = 2;
    const MeshResult<2> two = optimal_power_diagram<2>(square, *f, nullptr, o);
    CHECK((one.sites.positions - two.sites.positions).cwiseAbs().maxCoeff() == 0);
    CHECK((one.sites.weights - two.sites.weights).cwiseAbs().maxCoeff() == 0);
    CHECK(one.energy == two.energy);
  }
  MesherOptions o;
  o.n_sites = 100;
  o.init = Init::paper;
  int calls = 0;
  const MeshProgressCallback stop_at_third = [&](const MeshProgress&) { return ++calls < 3; };
  const MeshResult<2> stopped = optimal_power_diagram<2>(square, *aniso, nullptr, o, stop_at_third);
  CHECK(stopped.cancelled);
  CHECK(calls == 3);
  CHECK(std::isfinite(stopped.energy));
  CHECK(std::isnan(stopped.reference_energy));  // not computed after a cancel (mesher.h)
}

namespace {

// x^2 + y^2 that turns NaN after `good_calls` calls of values(), from any thread.
class FailingField final : public ScalarField {
 public:
  explicit FailingField(long good_calls) : good_calls_(good_calls) {}
  void values(const PointBatch& batch, double* out) const override {
    const bool bad = calls_.fetch_add(1) >= good_calls_;
    for (int k = 0; k < batch.size; ++k)
      out[k] = bad ? std::nan("") : batch.x[k] * batch.x[k] + batch.y[k] * batch.y[k];
  }
  std::string description() const override { return "x^2+y^2, then NaN"; }
  long calls() const { return calls_; }

 private:
  long good_calls_;
  mutable std::atomic<long> calls_{0};
};

}  // namespace

TEST_CASE("losing MCM trials are cut the same way in lockstep and afterwards, whatever the thread count" * doctest::skip(!opd::test::kOpenMP)) {
  // Lockstep runs when every trial has a thread (2 trials on 2 threads, 3 on
  // 3); otherwise the trials run to their ends and are cut back from their
  // snapshots. Both must give the same sites, cuts and evaluation counts.
  const auto f = make_builtin_field("cubic2");
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  // Two trials already take both paths (1 thread: cut afterwards; 2 and 3: lockstep);
  // under sanitizers, where this case is the second slowest, only they run.
  for (const int trials : {2, 3}) {
    if (kSanitized && trials == 3) break;
    MesherOptions o = short_schedule(120, 4);
    o.mcm.trials = trials;
    std::vector<MeshResult<2>> runs;
    for (const int threads : {1, 2, 3}) {
      o.threads = threads;
      runs.push_back(optimal_power_diagram<2>(square, *f, nullptr, o));
    }
    int cuts = 0;
    for (const MeshStage& stage : runs[0].stages) cuts += stage.cut;
    CAPTURE(trials);
    CHECK(cuts > 0);  // else this test exercises nothing
    for (std::size_t r = 1; r < runs.size(); ++r) {
      CAPTURE(r);
      CHECK((runs[0].sites.positions - runs[r].sites.positions).cwiseAbs().maxCoeff() == 0);
      CHECK((runs[0].sites.weights - runs[r].sites.weights).cwiseAbs().maxCoeff() == 0);
      REQUIRE(runs[0].stages.size() == runs[r].stages.size());
      for (std::size_t k = 0; k < runs[0].stages.size(); ++k) {
        CHECK(runs[0].stages[k].cut == runs[r].stages[k].cut);
        CHECK(runs[0].stages[k].evaluations == runs[r].stages[k].evaluations);
        CHECK(runs[0].stages[k].accepted == runs[r].stages[k].accepted);
      }
    }
    // Off, nothing is cut.
    o.threads = 2;
    o.mcm.cut_losers = false;
    const MeshResult<2> uncut = optimal_power_diagram<2>(square, *f, nullptr, o);
    int uncut_cuts = 0;
    for (const MeshStage& stage : uncut.stages) uncut_cuts += stage.cut;
    CHECK(uncut_cuts == 0);
  }
}

TEST_CASE("a NaN of f inside concurrent MCM trials is reported as the field's error") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  MesherOptions o;
  o.n_sites = 60;
  o.mcm.position_iterations = 4;
  o.mcm.weight_iterations = 0;
  o.metric_frame = false;
  o.local.max_iterations = 40;
  REQUIRE(o.mcm.trials == 2);
  // Where the first MCM round ends, counted on a field that never fails.
  FailingField counting(std::numeric_limits<long>::max());
  long round_end = -1;
  const MeshProgressCallback find_round_end = [&](const MeshProgress& p) {
    if (p.stage == "positions" && round_end < 0) round_end = counting.calls();
    return true;
  };
  optimal_power_diagram<2>(square, counting, nullptr, o, find_round_end);
  REQUIRE(round_end > 4000);
  for (const int threads : {1, 2}) {
    // Fails well inside the first round's trials (each evaluation calls f
    // twice per cell, 120 times for 60 sites).
    FailingField failing(round_end - 2000);
    o.threads = threads;
    CHECK_THROWS_AS(optimal_power_diagram<2>(square, failing, nullptr, o), FieldError);
  }
}

// No ';' in test names: CMake splits the discovered name there, and ctest then
// runs a filter that matches no test (this one passed for months without running).
TEST_CASE("end to end: x^2 + y^2 reaches the hexagonal lattice's energy, aniso100 against an aspect-8 grid") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const auto paraboloid = make_builtin_field("x2y2");
  MesherOptions o;
  o.n_sites = 200;
  o.mcm.position_iterations = 5;
  o.mcm.weight_iterations = 2;
  const MeshResult<2> r = optimal_power_diagram<2>(square, *paraboloid, nullptr, o);
  const double hex = hexagonal_reference(200, *paraboloid);
  MESSAGE("x^2+y^2, n=200: E = " << r.energy << ", hexagonal lattice " << hex);
  CHECK(r.energy <= 1.05 * hex);
  // 100 x^2 + y^2 with 200 sites: a 40 x 5 grid of 0.05 x 0.4 rectangles (aspect 8,
  // near the optimal 10) has E = 200 * (0.05*0.4) * (100^2 * 0.05^4 + 0.4^4) / 180.
  const auto aniso = make_builtin_field("aniso100");
  const double grid = 200 * 0.02 * (1e4 * std::pow(0.05, 4) + std::pow(0.4, 4)) / 180;
  // The default pipeline works in the mean metric frame, where the best cells
  // are regular hexagons: 10% below that grid. The paper's pipeline (its own
  // coordinates, every batch converged) does far worse with this short
  // schedule: 1.6 times the grid (and 4 times the framed result at n = 1000,
  // bench_paper --reference).
  const MeshResult<2> a = optimal_power_diagram<2>(square, *aniso, nullptr, o);
  MESSAGE("100x^2+y^2, n=200: E = " << a.energy << " (frame " << a.frame_stretch << ":1), 40x5 grid " << grid);
  CHECK(a.frame_stretch == doctest::Approx(10));
  CHECK(a.energy <= 0.9 * grid);
  // The comparisons below are claims about the pipelines, not about memory: their two
  // runs (converged batches) take 80% of this case, so sanitizer builds skip them.
  if (kSanitized) return;
  // Its energy varies with the seed (seeds 7-36: 2.0e-3 to 5.6e-3, above 2x
  // the grid for 13% of them), so the claims are on three seeds: the best
  // within 2x the grid, the median above the framed result.
  o.metric_frame = false;
  o.batch_lbfgs_iterations = 0;
  std::vector<double> plain;
  for (unsigned long long seed : {1, 2, 3}) {
    o.seed = seed;
    const MeshResult<2> r = optimal_power_diagram<2>(square, *aniso, nullptr, o);
    CHECK(r.frame_stretch == 1);
    plain.push_back(r.energy);
  }
  std::sort(plain.begin(), plain.end());
  MESSAGE("100x^2+y^2, n=200, no frame, seeds 1-3: E = " << plain[0] << ", " << plain[1] << ", " << plain[2]);
  CHECK(plain[0] <= 2 * grid);
  CHECK(plain[1] > 1.2 * a.energy);
  o.seed = 1;
  o.init = Init::metric;
  const MeshResult<2> m = optimal_power_diagram<2>(square, *aniso, nullptr, o);
  MESSAGE("100x^2+y^2, n=200, metric init: E = " << m.energy);
  CHECK(m.init_used == Init::metric);
  CHECK(m.energy <= 0.9 * grid);
}

TEST_CASE("automatic options: 2D's caps and trial stops, 3D's, and explicit values win") {
  MesherOptions o;
  CHECK_FALSE(o.mcm.position_iterations.has_value());
  const MesherOptions plane = o.resolved(2), space = o.resolved(3);
  CHECK(plane.mcm.position_iterations == 10);
  CHECK(plane.mcm.weight_iterations == 10);
  CHECK(plane.mcm.remaining_fraction == 3e-4);
  CHECK(space.mcm.position_iterations == 0);
  CHECK(space.mcm.weight_iterations == 5);
  CHECK(space.mcm.remaining_fraction == 1e-3);
  CHECK(plane.resolved(3).mcm.weight_iterations == 10);  // resolved once, for good
  o.mcm.position_iterations = 4;
  o.mcm.weight_iterations = 0;
  o.mcm.remaining_fraction = 0.5;
  for (int dimension : {2, 3}) {
    const MesherOptions r = o.resolved(dimension);
    CHECK(r.mcm.position_iterations == 4);
    CHECK(r.mcm.weight_iterations == 0);
    CHECK(r.mcm.remaining_fraction == 0.5);
  }
  // A 3D run by default: the position stage is there (stage names are a
  // contract of report.json) but does no work.
  const auto f = make_builtin_field("fig15");
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  MesherOptions d;
  d.n_sites = 40;
  d.batches = 4;
  d.mcm.weight_iterations = 1;
  d.local.max_iterations = 30;
  const MeshResult<3> r = optimal_power_diagram<3>(cube, *f, nullptr, d);
  REQUIRE(r.stages.size() == 4);
  CHECK(r.stages[1].name == "positions");
  CHECK(r.stages[1].evaluations == 0);
  CHECK(r.stages[1].accepted + r.stages[1].rejected == 0);
  CHECK(r.stages[1].energy == r.stages[0].energy);
  CHECK(r.stages[2].accepted + r.stages[2].rejected == 1);
  d.mcm.position_iterations = 1;
  const MeshResult<3> with = optimal_power_diagram<3>(cube, *f, nullptr, d);
  CHECK(with.stages[1].accepted + with.stages[1].rejected == 1);
  CHECK(with.stages[1].evaluations > 0);
}

TEST_CASE("the result's reference energy is a fresh degree-20 evaluation of its sites, the energy the working rule's") {
  // A quartic: the working rule (degree 4) is not exact, degree 10 is.
  // Anisotropic, so that with the metric frame the run takes the frame's path.
  const auto quartic = make_field("16*x^4+y^4");
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  for (bool frame : {false, true}) {
    MesherOptions o = short_schedule(60, 1);
    o.metric_frame = frame;
    const MeshResult<2> r = optimal_power_diagram<2>(square, *quartic, nullptr, o);
    EnergyOptions e;
    e.gradient = false;
    const double working = opd_energy<2>(r.sites, square, *quartic, nullptr, e).energy;
    e.quadrature_degree = 20;
    const double truth = opd_energy<2>(r.sites, square, *quartic, nullptr, e).energy;
    MESSAGE("16x^4+y^4, n=60, frame " << r.frame_stretch << ": working rule " << r.energy << ", reference "
                                        << r.reference_energy);
    CHECK((r.frame_stretch > 1) == frame);
    CHECK(std::abs(r.energy - working) <= 1e-12 * working);
    CHECK(std::abs(r.reference_energy - truth) <= 1e-12 * truth);
    CHECK(r.reference_error <= 1e-12 * truth);
    CHECK(std::abs(r.energy - truth) > 1e-3 * truth);  // the working rule is off by more
  }
}

TEST_CASE("bad mesher options are rejected") {
  MesherOptions o;
  o.n_sites = 0;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.mcm.position_iterations = -2;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.lambda = -1;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  CHECK_THROWS_AS(parse_init("best"), std::invalid_argument);
  o = MesherOptions{};
  o.local.max_iterations = 0;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.mcm.remaining_fraction = -0.5;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.mcm.relative_decrease = -1;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.mcm.weight_iterations = -2;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  CHECK_NOTHROW(MesherOptions{}.check());  // every automatic value is valid
  o = MesherOptions{};
  o.local.max_move = 0;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.mcm.rejection_shrink = 0;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o.mcm.rejection_shrink = 1.5;
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o.mcm.rejection_shrink = std::nan("");
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
  o = MesherOptions{};
  o.local.remaining_fraction = std::nan("");
  CHECK_THROWS_AS(o.check(), std::invalid_argument);
}
