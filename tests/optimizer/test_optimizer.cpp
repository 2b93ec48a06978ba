// Local search, the paper's driver, OVT/CVT and the site moves.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <limits>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/field_factory.h"
#include "opd/local_search.h"
#include "opd/mesher.h"
#include "opd/ovt.h"
#include "opd/site_operations.h"
#include "test_support.h"

using namespace opd;
using opd::test::kSanitized;
using opd::test::random_sites;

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

TEST_CASE("different seeds give unrelated streams, not shifted copies") {
  // Regression: seeding splitmix64 with seed * step made seed s + 2k the
  // stream of seed s shifted by 2k draws, so a disk's rejection sampling gave
  // seeds 1 and 3 the same sites. Look for any shared draw among close seeds.
  std::vector<std::vector<std::uint64_t>> streams;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    Random random(seed);
    std::vector<std::uint64_t> draws(1000);
    for (auto& d : draws) d = random.next();
    std::sort(draws.begin(), draws.end());
    streams.push_back(draws);
  }
  for (std::size_t a = 0; a < streams.size(); ++a)
    for (std::size_t b = a + 1; b < streams.size(); ++b) {
      std::vector<std::uint64_t> shared;
      std::set_intersection(streams[a].begin(), streams[a].end(), streams[b].begin(), streams[b].end(),
                            std::back_inserter(shared));
      CHECK_MESSAGE(shared.empty(), "seeds " << a << " and " << b << " share draws");
    }
  const Domain2 disk = disk_domain(Vec2(0, 0), 1);
  CHECK((random_sites<2>(disk, 50, 1) - random_sites<2>(disk, 50, 3)).cwiseAbs().maxCoeff() > 0.1);
}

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

TEST_CASE("a thread budget changing between evaluations changes nothing but the threads") {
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

TEST_CASE("a long thin cell is split across its short axis") {
  const Domain2 strip = Domain2::box(Vec2(0, 0), Vec2(4, 0.5));
  Points<2> one(2, 1);
  one << 1.0, 0.2;
  PowerDiagram2 d;
  d.compute(one, Eigen::VectorXd(), strip);
  const CellShape<2> shape = cell_shape<2>(d.cell(0));
  // The cell is the strip: centroid (2, 0.25), short axis y, short side 0.5
  // (variance 0.5^2 / 12 along y).
  CHECK(shape.centroid.x() == doctest::Approx(2.0));
  CHECK(std::abs(shape.short_axis.y()) == doctest::Approx(1.0));
  CHECK(shape.short_length == doctest::Approx(0.5));
  // The paper's insertion: the new site next to the old one along the short axis
  // (y); the other reading splits along the long axis (x).
  Vec2 a, b;
  split_cell<2>(shape, SplitAxis::short_axis, a, b);
  CHECK(a.x() == doctest::Approx(2.0));
  CHECK(b.x() == doctest::Approx(2.0));
  CHECK(std::abs(a.y() - b.y()) == doctest::Approx(0.25));
  split_cell<2>(shape, SplitAxis::long_axis, a, b);
  CHECK(a.y() == doctest::Approx(0.25));
  CHECK(b.y() == doctest::Approx(0.25));
  CHECK(std::abs(a.x() - b.x()) == doctest::Approx(0.25));
  CHECK(std::abs(shape.long_axis.x()) == doctest::Approx(1.0));
  CHECK(shape.long_length == doctest::Approx(4.0));
  // In f's metric, S = |H|^(1/2) with 1% of the top eigenvalue added: under
  // H = diag(1, 900) the 4 x 0.5 strip measures 4 sqrt(10) = 12.6 by
  // 0.5 sqrt(909) = 15.1, longest along y; under diag(1, 49) 4.9 by 3.5, and
  // under diag(4, 1) or H = 0, along x. Negative eigenvalues count by their size.
  const auto metric = [&](double hxx, double hyy, double hxy = 0) {
    Eigen::Matrix2d H;
    H << hxx, hxy, hxy, hyy;
    return metric_long_axis<2>(shape, H);
  };
  CHECK(std::abs(metric(1, 900).y()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(-1, -900).y()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(4, 1).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(0, 0).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(1, 49).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(NAN, 1).x()) == doctest::Approx(1.0));
  // A rotated metric: H with eigenvector (1, 1) / sqrt(2) of eigenvalue 200
  // and (1, -1) / sqrt(2) of 0 makes the strip's x extent 10x longer along
  // (1, 1) in metric units; the axis comes back in the domain's coordinates.
  const Vec2 diagonal = metric(100, 100, 100);
  CHECK(diagonal.norm() == doctest::Approx(1.0));
  CHECK(diagonal.x() * diagonal.y() > 0);
  CellShape<2> split_shape = shape;
  split_shape.metric_axis = metric(1, 900);
  split_cell<2>(split_shape, SplitAxis::metric_axis, a, b);
  CHECK(std::abs(a.y() - b.y()) == doctest::Approx(0.25));  // a quarter of the short side each way
  CHECK(a.x() == doctest::Approx(2.0));
  split_shape.metric_axis.setZero();  // not set: the long axis
  split_cell<2>(split_shape, SplitAxis::metric_axis, a, b);
  CHECK(std::abs(a.x() - b.x()) == doctest::Approx(0.25));
  // 3D: a slab thin along z.
  const Domain3 slab = Domain3::box(Vec3(0, 0, 0), Vec3(2, 3, 0.3));
  Points<3> one3(3, 1);
  one3 << 1, 1, 0.1;
  PowerDiagram3 d3;
  d3.compute(one3, Eigen::VectorXd(), slab);
  const CellShape<3> s3 = cell_shape<3>(d3.cell(0));
  CHECK(std::abs(s3.short_axis.z()) == doctest::Approx(1.0));
  CHECK(s3.short_length == doctest::Approx(0.3));
}

TEST_CASE("a weighted split keeps half of the host's cell and gives the new site the rest, in any gauge") {
  // Four 1 x 0.5 cells of [0, 2] x [0, 1] (sites at the cell centres, no weights),
  // and the same diagram in a squashed, shifted gauge like the OVT one: x -> s x + t,
  // w -> (s^2 - s) |x|^2 + 2 t.(s x) change every power distance into s times it
  // plus one function of y, so the cells are the same, with the sites far outside
  // them (bench_soak seed 250). A fifth site, hidden, is to be revived.
  const Domain2 box = Domain2::box(Vec2(0, 0), Vec2(2, 1));
  Points<2> plain(2, 5);
  plain << 0.5, 1.5, 0.5, 1.5, -50, 0.25, 0.25, 0.75, 0.75, 50;
  Eigen::VectorXd plain_w = Eigen::VectorXd::Zero(5);
  plain_w[4] = -1e6;
  const double s = 0.05;
  const Vec2 t(3, -2);
  Points<2> squashed(2, 5);
  Eigen::VectorXd squashed_w(5);
  for (int i = 0; i < 5; ++i) {
    squashed.col(i) = s * plain.col(i) + t;
    squashed_w[i] = s * plain_w[i] + (s * s - s) * plain.col(i).squaredNorm() + 2 * t.dot(s * plain.col(i));
  }
  std::vector<double> measures[2];
  int gauge = 0;
  for (auto* sw : {&plain, &squashed}) {
    Points<2>& sites = *sw;
    Eigen::VectorXd& weights = gauge == 0 ? plain_w : squashed_w;
    PowerDiagram2 d;
    d.compute(sites, weights, box);
    for (int i = 0; i < 4; ++i) CHECK(d.cell(i).measure == doctest::Approx(0.5));
    REQUIRE(d.cell(4).empty);
    // Revive site 4 in cell 0 ([0, 1] x [0, 0.5], short axis y): the host keeps
    // exactly [0, 1] x [0, 0.25] (it loses only to the new site, across y = 0.25),
    // the new cell holds [0, 1] x [0.25, 0.5] and a little of the neighbours.
    Vec2 site;
    split_weighted<2>(d, sites, weights, 0, SplitAxis::short_axis, site, weights[4]);
    sites.col(4) = site;
    d.compute(sites, weights, box);
    REQUIRE_FALSE(d.cell(4).empty);
    CHECK(d.cell(0).measure == doctest::Approx(0.25).epsilon(1e-12));
    CHECK(d.cell(0).centroid.y() == doctest::Approx(0.125).epsilon(1e-12));
    CHECK(d.cell(4).measure > 0.25);
    CHECK(d.cell(4).measure < 0.4);
    CHECK(d.total_measure() == doctest::Approx(2).epsilon(1e-14));
    for (int i = 0; i < 5; ++i) measures[gauge].push_back(d.cell(i).measure);
    ++gauge;
  }
  // The same cells in both gauges: the split follows the gauge.
  for (int i = 0; i < 5; ++i) CHECK(measures[1][i] == doctest::Approx(measures[0][i]).epsilon(1e-9));
}

TEST_CASE("OVT with f = |x|^2 is CVT") {
  const auto paraboloid = make_builtin_field("x2y2");
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  Points<2> x = random_sites<2>(square, 80, 3);
  Points<2> p;
  Eigen::VectorXd w;
  ovt_power_diagram<2>(x, *paraboloid, p, w);
  // grad f / 2 = x and |x|^2 + |x|^2 - 2|x|^2 = 0: the Voronoi diagram of x.
  CHECK((p - x).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(w.cwiseAbs().maxCoeff() < 1e-12);
  // OVT Lloyd = plain Lloyd on Voronoi cells (written out here independently).
  Points<2> lloyd = x;
  PowerDiagram2 d;
  for (int it = 0; it < 10; ++it) {
    d.compute(lloyd, Eigen::VectorXd(), square);
    for (int i = 0; i < lloyd.cols(); ++i) lloyd.col(i) = d.cell(i).centroid;
  }
  LloydOptions o;
  o.iterations = 10;
  o.tolerance = 0;
  ovt_lloyd<2>(x, square, *paraboloid, o);
  CHECK((x - lloyd).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("rewriting a power diagram into a box keeps every cell") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const auto f = make_builtin_field("aniso100");
  Points<2> x = random_sites<2>(square, 60, 4), p;
  Eigen::VectorXd w;
  ovt_power_diagram<2>(x, *f, p, w);  // sites spread over [-100, 100] x [-1, 1]
  PowerDiagram2 before, after;
  before.compute(p, w, square);
  fit_power_diagram_in_box<2>(p, w, square.bounding_box());
  CHECK(((p.array() >= -1) && (p.array() <= 1)).all());
  after.compute(p, w, square);
  for (int i = 0; i < 60; ++i) CHECK(after.cell(i).measure == doctest::Approx(before.cell(i).measure).epsilon(1e-9));
}

TEST_CASE("aligning a power diagram with its cells keeps every cell and undoes a gauge change") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const Points<2> q = random_sites<2>(square, 60, 6);
  // The Voronoi diagram of q in another gauge: sites 0.01 q + t, c = 0.01 |q|^2.
  const Vec2 t(0.3, -0.2);
  Points<2> p = 0.01 * q;
  p.colwise() += t;
  Eigen::VectorXd w(60);
  for (int i = 0; i < 60; ++i) w[i] = p.col(i).squaredNorm() - 0.01 * q.col(i).squaredNorm();
  PowerDiagram2 voronoi, before, after;
  voronoi.compute(q, Eigen::VectorXd::Zero(60), square);
  before.compute(p, w, square);
  align_power_diagram<2>(p, w, q);
  after.compute(p, w, square);
  CHECK((p - q).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(w.cwiseAbs().maxCoeff() < 1e-12);
  for (int i = 0; i < 60; ++i) {
    CHECK(before.cell(i).measure == doctest::Approx(voronoi.cell(i).measure).epsilon(1e-9));
    CHECK(after.cell(i).measure == doctest::Approx(voronoi.cell(i).measure).epsilon(1e-9));
  }
  // An OVT diagram of an anisotropic f: its sites come nearer their cells' centroids.
  const auto f = make_builtin_field("aniso100");
  Points<2> ovt;
  Eigen::VectorXd ovt_w;
  ovt_power_diagram<2>(q, *f, ovt, ovt_w);
  PowerDiagram2 ovt_before;
  ovt_before.compute(ovt, ovt_w, square);
  auto distance = [&](const Points<2>& sites) {
    double sum = 0;
    for (int i = 0; i < 60; ++i)
      if (!ovt_before.cell(i).empty) sum += (sites.col(i) - ovt_before.cell(i).centroid).norm();
    return sum;
  };
  Points<2> centroids(2, 60);
  for (int i = 0; i < 60; ++i) centroids.col(i) = ovt_before.cell(i).empty ? q.col(i) : Vec2(ovt_before.cell(i).centroid);
  const double far = distance(ovt);
  align_power_diagram<2>(ovt, ovt_w, centroids);
  CHECK(distance(ovt) < 0.5 * far);
  PowerDiagram2 ovt_after;
  ovt_after.compute(ovt, ovt_w, square);
  for (int i = 0; i < 60; ++i) CHECK(ovt_after.cell(i).measure == doctest::Approx(ovt_before.cell(i).measure).epsilon(1e-9));
}

// A schedule short enough for a unit test: 2 position+weight iterations,
// 60 L-BFGS iterations per search.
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

TEST_CASE("losing MCM trials are cut the same way in lockstep and afterwards, whatever the thread count") {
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
  o.metric_frame = false;
  o.batch_lbfgs_iterations = 0;
  const MeshResult<2> plain = optimal_power_diagram<2>(square, *aniso, nullptr, o);
  MESSAGE("100x^2+y^2, n=200, no frame: E = " << plain.energy);
  CHECK(plain.frame_stretch == 1);
  CHECK(plain.energy <= 2 * grid);
  CHECK(plain.energy > 1.2 * a.energy);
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
