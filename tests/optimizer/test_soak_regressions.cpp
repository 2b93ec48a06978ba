// Failures bench_soak found (bench/bench_soak.cpp, README "Robustness"), each as the
// smallest reproducer. Skipped ones are open bugs: remove the skip with the fix.
#include <doctest/doctest.h>

#include "opd/field_factory.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"

using namespace opd;

// bench_soak --seed 65 --runs 1: the metric (OVT) initialization in a thin triangle
// leaves 77 of 198 cells empty; the three revival rounds at the end do not bring them
// back (paper and random initializations give none). Open: optimizer/src/mesher.cpp.
TEST_CASE("soak seed 65: metric initialization in a thin triangle leaves no empty cell" * doctest::skip()) {
  const Domain2 triangle = convex_polygon_domain({Vec2(-0.82061479528166026, 0.74916067976040113),
                                                  Vec2(-0.93731848905351778, 0.83904837751285766),
                                                  Vec2(-0.7555100106384145, -0.25415026212550179)});
  const auto f = make_field("(3.60059)*x^2+(18.8883)*y^2+(-13.6411)*x*y+(-0.262824)*x");
  const auto rho = make_field("1+(0.731123)*sin((1.76197)*x+y)");
  MesherOptions o;
  o.seed = 65;
  o.n_sites = 198;
  o.init = Init::metric;
  o.position_iterations = 0;
  o.weight_iterations = 0;
  o.max_rejections = 1;
  o.local.max_iterations = 12;
  o.mcm_lbfgs_iterations = 6;
  o.lloyd_iterations = 5;
  const MeshResult<2> result = optimal_power_diagram<2>(triangle, *f, rho.get(), o);
  CHECK(result.n_empty == 0);
  PowerDiagram2 diagram;
  diagram.compute(result.sites, result.weights, triangle);
  CHECK(diagram.empty_count() == 0);
}
