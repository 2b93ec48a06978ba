// OVT / CVT and the power-diagram rewrites (box fitting, alignment with the cells).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/ovt.h"
#include "opd/power_diagram.h"
#include "test_support.h"

using namespace opd;
using opd::test::random_sites;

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
  // OVT Lloyd = plain Lloyd on Voronoi cells (written out independently).
  const Points<2> lloyd = opd::test::plain_lloyd<2>(x, square, 10);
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
