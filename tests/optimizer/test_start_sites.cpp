// optimal_power_diagram from given sites: the start is the given diagram (also
// through the metric frame), the result never worse than it, deterministic,
// and bad starts are refused.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"
#include "test_support.h"

using namespace opd;

namespace {

MesherOptions short_schedule(int threads) {
  MesherOptions o;
  o.n_sites = 60;
  o.mcm.position_iterations = 2;
  o.mcm.weight_iterations = 2;
  o.local.max_iterations = 60;
  o.threads = threads;
  return o;
}

}  // namespace

TEST_CASE("a start from given sites is that diagram, through the metric frame too, and the result is no worse") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  // aniso100 runs in a frame stretched 10:1, x4y4 (round on average) without one.
  for (const char* name : {"aniso100", "x4y4"}) {
    CAPTURE(std::string(name));
    const auto f = make_builtin_field(name);
    const MeshResult<2> first = optimal_power_diagram<2>(square, *f, nullptr, short_schedule(1));
    CHECK((std::string(name) == "aniso100") == (first.frame_stretch > 1.05));
    const EnergyResult<2> start = opd_energy<2>(first.sites, square, *f, nullptr);
    REQUIRE(start.n_empty == 0);
    // No stage after the start and no polish: the given diagram comes back, as
    // cells of the same measures (whatever gauge the frame gave its sites).
    MesherOptions none = short_schedule(1);
    none.mcm.position_iterations = none.mcm.weight_iterations = 0;
    none.polish = false;
    const MeshResult<2> same = optimal_power_diagram<2>(square, *f, nullptr, none, first.sites);
    REQUIRE(same.stages.size() == 3);
    CHECK(same.stages[0].name == "start");
    CHECK(same.from_start);
    // The start's energy, computed in the frame, is the given diagram's.
    CHECK(same.stages[0].energy == doctest::Approx(start.energy).epsilon(1e-9));
    PowerDiagram2 a, b;
    a.compute(first.sites.positions, first.sites.weights, square);
    b.compute(same.sites.positions, same.sites.weights, square);
    for (int i = 0; i < 60; ++i) CHECK(b.cell(i).measure == doctest::Approx(a.cell(i).measure).epsilon(1e-9));
    // The full schedule from there: accepted steps only, then the polish.
    const MeshResult<2> better = optimal_power_diagram<2>(square, *f, nullptr, short_schedule(1), first.sites);
    CHECK(better.stages[0].name == "start");
    CHECK(better.energy <= start.energy * (1 + 1e-12));
    CHECK(better.n_empty == 0);
    const MeshResult<2> two = optimal_power_diagram<2>(square, *f, nullptr, short_schedule(2), first.sites);
    CHECK((better.sites.positions - two.sites.positions).cwiseAbs().maxCoeff() == 0);
    CHECK(better.energy == two.energy);
  }
}

TEST_CASE("a start with empty cells gets them revived, and no weights means zeros") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const auto f = make_builtin_field("x2y2");
  // 40 sites, two of them hidden: a duplicate and one buried under big weights.
  Points<2> sites = opd::test::random_sites<2>(square, 40, 5);
  sites.col(1) = sites.col(0);
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(40);
  weights[2] = -10;
  MesherOptions o = short_schedule(1);
  o.mcm.position_iterations = o.mcm.weight_iterations = 0;
  o.polish = false;
  const MeshResult<2> r = optimal_power_diagram<2>(square, *f, nullptr, o, WeightedSites<2>(sites, weights));
  CHECK(r.n_empty == 0);
  CHECK(opd_energy<2>(r.sites, square, *f, nullptr).n_empty == 0);
  const MeshResult<2> zero = optimal_power_diagram<2>(square, *f, nullptr, o, WeightedSites<2>(sites, Eigen::VectorXd()));
  CHECK(zero.n_empty == 0);
}

TEST_CASE("bad starts are refused, naming the site") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const auto f = make_builtin_field("x2y2");
  const MesherOptions o = short_schedule(1);
  Points<2> sites = opd::test::random_sites<2>(square, 10, 3);
  auto message = [&](const Points<2>& s, const Eigen::VectorXd& w) {
    try {
      optimal_power_diagram<2>(square, *f, nullptr, o, WeightedSites<2>(s, w));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message(Points<2>(2, 0), Eigen::VectorXd()).find("no start sites") != std::string::npos);
  CHECK(message(sites, Eigen::VectorXd::Zero(9)).find("9 start weights for 10") != std::string::npos);
  Points<2> outside = sites;
  outside(0, 4) = 1.5;
  CHECK(message(outside, Eigen::VectorXd()).find("start site 5 of 10 (1.5, ") != std::string::npos);
  Points<2> nan = sites;
  nan(1, 7) = std::numeric_limits<double>::quiet_NaN();
  CHECK(message(nan, Eigen::VectorXd()).find("start site 8 of 10 is not finite") != std::string::npos);
}
