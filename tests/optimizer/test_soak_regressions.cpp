// Failures bench_soak found (bench/bench_soak.cpp, README "Robustness"), each as the
// smallest reproducer. Skipped ones are open bugs: remove the skip with the fix.
#include <doctest/doctest.h>

#include <string>

#include "opd/field_factory.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"
#include "soak_schedule.h"

using namespace opd;

namespace {

// bench_soak's short schedule (bench/bench_soak.cpp, run_one) with the metric
// initialization; stage iterations and batches as the failing run drew them.
MesherOptions soak_options(int seed, int n_sites, int batches, int position_iterations, int weight_iterations) {
  MesherOptions o;
  o.seed = seed;
  o.n_sites = n_sites;
  o.init = Init::metric;
  soak::apply_short_schedule(o, batches, position_iterations, weight_iterations);
  // The MCM schedule of the failing runs: one trial at a time, searches to
  // their cap, no polish.
  o.mcm.trials = 1;
  o.mcm.relative_decrease = 0;
  o.mcm.remaining_fraction = 0;
  o.mcm.rejection_shrink = 1;
  o.polish = false;
  return o;
}

// bench_soak's checks: no empty cell, by the result and by a fresh diagram of the
// returned sites, whose measures sum to the domain's.
void check_no_empty_cell(const Domain2& domain, const std::string& f, const std::string& rho, const MesherOptions& o) {
  const auto field = make_field(f);
  const auto density = rho.empty() ? nullptr : make_field(rho);
  const MeshResult<2> result = optimal_power_diagram<2>(domain, *field, density.get(), o);
  CHECK(result.n_empty == 0);
  PowerDiagram2 diagram;
  diagram.compute(result.sites.positions, result.sites.weights, domain);
  CHECK(diagram.n_empty() == 0);
  CHECK(diagram.total_measure() == doctest::Approx(domain.measure()).epsilon(1e-9));
}

}  // namespace

// bench_soak --seed 65 --runs 1: the metric (OVT) initialization in a thin triangle
// left 77 of 198 cells empty, and the three revival rounds at the end did not bring
// them back (paper and random initializations gave none). Passes since the mesher runs
// in the mean metric frame of f (main, 3b43e82).
TEST_CASE("soak seed 65: metric initialization in a thin triangle leaves no empty cell") {
  const Domain2 triangle = convex_polygon_domain({Vec2(-0.82061479528166026, 0.74916067976040113),
                                                  Vec2(-0.93731848905351778, 0.83904837751285766),
                                                  Vec2(-0.7555100106384145, -0.25415026212550179)});
  // The paper's 20 batches, no MCM stage: the reproducer's options, not the draws.
  check_no_empty_cell(triangle, "(3.60059)*x^2+(18.8883)*y^2+(-13.6411)*x*y+(-0.262824)*x",
                      "1+(0.731123)*sin((1.76197)*x+y)", soak_options(65, 198, 20, 0, 0));
}

// bench_soak --seed 250 --runs 1: the same in a thin pentagon with f = 4 x^4 (convex,
// so the metric initialization runs): 2 of 55 cells stay empty (6 with these options),
// also after 3b43e82. The revival moved an empty site into the highest-error cell
// split at its centroid, which in the OVT gauge (sites far from their cells) gave
// no cell; passes since revived sites get the weight that wins them half the host
// (split_weighted, robust2).
TEST_CASE("soak seed 250: metric initialization in a thin pentagon leaves no empty cell") {
  const Domain2 pentagon = convex_polygon_domain({Vec2(-0.23303007533427206, -0.49071901571592225),
                                                  Vec2(-1.6840011420218446, -1.0061121770702541),
                                                  Vec2(0.2303806828276731, -1.1405107096434679),
                                                  Vec2(0.56315068727270856, -0.98126951965839004),
                                                  Vec2(0.61749981217416727, -0.90940165843612097)});
  check_no_empty_cell(pentagon, "(4.01235)*x^4", "1+(0.729033)*sin((0.924478)*x+y)", soak_options(250, 55, 20, 0, 0));
}

// bench_soak --seed 298 --runs 1 (after main's a37f9db reseeded the soak): metric
// initialization, f = radial3 in a disk. The first weighted revival placed each
// site against a stale diagram and kept the local search's result, which hid 45
// of 71 cells again: 59 empty at the end (the paper's move gave 0 here).
// Passes since each split sees the previous ones and a search that hides more
// cells than the revival left is undone.
TEST_CASE("soak seed 298: metric initialization in a disk with radial3 leaves no empty cell") {
  const Domain2 disk = disk_domain(Vec2(1.4924751752812777, 0.1686944782638089), 1.318345433097001, 125);
  check_no_empty_cell(disk, "radial3", "", soak_options(298, 71, 2, 0, 1));
}

// bench_soak --seed 925 --runs 1 (the 3000-run soak): metric initialization, f =
// radial3 in a thin heptagon. Failed with main's revival (the paper's move), and
// with a weighted revival whose step followed the cells (10 revivals emptied 136
// cells) or a tenth of the nearest site alone (hosts split again and again gave
// revived cells that existed in the metric frame by power differences of 1e-14,
// and 15 of them vanished when the diagram was mapped back to the world).
TEST_CASE("soak seed 925: metric initialization in a thin heptagon with radial3 leaves no empty cell") {
  const Domain2 heptagon = convex_polygon_domain(
      {Vec2(-0.069469750280022002, 0.057066966582922485), Vec2(-0.77032819398878771, -0.93795045958558421),
       Vec2(-0.6867486917589104, -1.1384712856204571), Vec2(-0.59822400987223845, -1.2589819760690464),
       Vec2(-0.47622488584189338, -1.3308505883556188), Vec2(-0.4659230738057405, -1.3327562345353794),
       Vec2(-0.44608707572209277, -1.3346972634665653)});
  check_no_empty_cell(heptagon, "radial3", "", soak_options(925, 176, 3, 1, 0));
}
