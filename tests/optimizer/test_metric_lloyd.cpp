// The |H| surrogate's diagrams against diagrams known in closed form: where |H|
// is constant the surrogate is the quadratic with that Hessian, whose tangent
// planes give the Voronoi diagram (|H| = I) or the OVT diagram of a convex
// quadratic, both computed by other code.
#include <doctest/doctest.h>

#include "opd/field_factory.h"
#include "opd/mesher.h"
#include "opd/metric_lloyd.h"
#include "opd/ovt.h"
#include "opd/site_operations.h"
#include "test_support.h"

using namespace opd;
using opd::test::random_sites;

namespace {

// Cell by cell, the measures of the metric diagram of `sites` for f and of the
// power diagram (p, w), relative to the mean cell; the largest difference.
template <int D>
double largest_measure_difference(const Points<D>& sites, const Domain<D>& domain, const ScalarField& f,
                                  const Points<D>& p, const Eigen::VectorXd& w) {
  PowerDiagram<D> voronoi, metric, expected;
  voronoi.compute(sites, Eigen::VectorXd(), domain);
  Points<D> q;
  Eigen::VectorXd v;
  metric_power_diagram<D>(sites, voronoi, f, q, v);
  metric.compute(q, v, domain);
  expected.compute(p, w, domain);
  const double mean = domain.measure() / sites.cols();
  double largest = 0;
  for (int i = 0; i < sites.cols(); ++i)
    largest = std::max(largest, std::abs(metric.cell(i).measure - expected.cell(i).measure) / mean);
  return largest;
}

}  // namespace

TEST_CASE("the |H| diagram of a saddle with |H| = I, and of a flat f, is the Voronoi diagram") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const Points<2> x = random_sites<2>(square, 120, 11);
  for (const char* formula : {"x*y", "x^2-y^2", "3*x-2*y"}) {
    CAPTURE(formula);
    const auto f = make_field(formula);
    // Finite-difference Hessians (formulas): |H| is I to about 1e-7.
    CHECK(largest_measure_difference<2>(x, square, *f, x, Eigen::VectorXd::Zero(120)) < 1e-5);
  }
}

TEST_CASE("the |H| diagram of a convex quadratic is its OVT diagram, in 2D and 3D") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const Points<2> x = random_sites<2>(square, 100, 12);
  const auto f2 = make_field("x^2+4*y^2+x*y");
  Points<2> p2;
  Eigen::VectorXd w2;
  ovt_power_diagram<2>(x, *f2, p2, w2);
  CHECK(largest_measure_difference<2>(x, square, *f2, p2, w2) < 1e-5);

  // x y + z^2 has |H| = diag(1, 1, 2): the OVT diagram of x^2/2 + y^2/2 + z^2.
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const Points<3> y = random_sites<3>(cube, 80, 13);
  const auto saddle = make_field("x*y+z^2"), convex = make_field("0.5*x^2+0.5*y^2+z^2");
  Points<3> p3;
  Eigen::VectorXd w3;
  ovt_power_diagram<3>(y, *convex, p3, w3);
  CHECK(largest_measure_difference<3>(y, cube, *saddle, p3, w3) < 1e-5);
}

TEST_CASE("|H| Lloyd on a saddle with |H| = I is CVT Lloyd") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  Points<2> x = random_sites<2>(square, 80, 14);
  const Points<2> lloyd = opd::test::plain_lloyd<2>(x, square, 8);
  LloydOptions o;
  o.iterations = 8;
  o.tolerance = 0;
  Points<2> p;
  Eigen::VectorXd w;
  const auto f = make_field("x*y");
  CHECK(metric_lloyd<2>(x, square, *f, o, p, w) == 8);
  CHECK((x - lloyd).cwiseAbs().maxCoeff() < 1e-5);
  // The returned diagram is the Voronoi diagram of the result, up to a gauge.
  PowerDiagram2 returned, voronoi;
  returned.compute(p, w, square);
  voronoi.compute(x, Eigen::VectorXd(), square);
  for (int i = 0; i < x.cols(); ++i)
    CHECK(returned.cell(i).measure == doctest::Approx(voronoi.cell(i).measure).epsilon(1e-4));
}

TEST_CASE("the metric start of a non-convex f follows |H|: no empty cell, below the random start") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  const auto f = make_field("x^3+y^3");  // |H| = diag(6|x|, 6|y|): flat along the axes
  MesherOptions o;
  o.n_sites = 150;
  o.mcm.position_iterations = 0;
  o.mcm.weight_iterations = 0;
  o.polish = false;
  o.init = Init::metric;
  const MeshResult<2> metric = optimal_power_diagram<2>(square, *f, nullptr, o);
  CHECK(metric.init_used == Init::metric);
  CHECK(metric.n_empty == 0);
  o.init = Init::random;
  const MeshResult<2> random = optimal_power_diagram<2>(square, *f, nullptr, o);
  CHECK(metric.energy < random.energy);
}

TEST_CASE("site offsets: a closed form, and OVT sites of x^4 + y^4 far from their cells in the best gauge") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  Points<2> x = random_sites<2>(square, 100, 15);
  Points<2> shifted = x;
  shifted.row(0).array() += 0.06;
  shifted.row(1).array() -= 0.08;  // every site 0.1 away; the mean spacing is 0.2
  CHECK(mean_site_offset<2>(shifted, x, square) == doctest::Approx(0.5).epsilon(1e-12));

  LloydOptions o;
  o.iterations = 30;
  Points<2> p;
  Eigen::VectorXd w;
  const auto round = make_field("x^2+y^2"), quartic = make_field("x^4+y^4");
  Points<2> y = x;
  ovt_lloyd<2>(y, square, *round, o);
  ovt_power_diagram<2>(y, *round, p, w);
  align_power_diagram<2>(p, w, y);
  CHECK(mean_site_offset<2>(p, y, square) < 1e-9);
  ovt_lloyd<2>(x, square, *quartic, o);
  ovt_power_diagram<2>(x, *quartic, p, w);
  align_power_diagram<2>(p, w, x);
  CHECK(mean_site_offset<2>(p, x, square) > 1);
}
