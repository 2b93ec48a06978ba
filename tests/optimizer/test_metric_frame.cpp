// The mean metric frame: closed forms for constant Hessians, and the change of
// coordinates checked against independent recomputations (finite differences,
// a second diagram, domain measures).
#include <doctest/doctest.h>

#include <cmath>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "opd/metric_frame.h"
#include "opd/site_operations.h"

using namespace opd;

TEST_CASE("metric frame of constant Hessians: closed forms") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  // H = diag(200, 2): cells round in |H| / sqrt(det) = diag(10, 0.1), so
  // x = B y with B = diag(10^-1/2, 10^1/2) and aspect ratio 10.
  const MetricFrame<2> aniso = mean_metric_frame<2>(square, *make_builtin_field("aniso100"), nullptr);
  CHECK(aniso.stretch == doctest::Approx(10).epsilon(1e-9));
  CHECK(aniso.B(0, 0) == doctest::Approx(1 / std::sqrt(10.0)).epsilon(1e-9));
  CHECK(aniso.B(1, 1) == doctest::Approx(std::sqrt(10.0)).epsilon(1e-9));
  CHECK(std::abs(aniso.B(0, 1)) < 1e-12);
  // Round Hessians, or round on average by symmetry: identity (up to the
  // quadrature's asymmetry: cells are fanned from one of their vertices).
  for (const char* name : {"x2y2", "x4y4", "xy"}) {
    const MetricFrame<2> round = mean_metric_frame<2>(square, *make_builtin_field(name), nullptr);
    CHECK(round.stretch < 1 + 1e-5);
    CHECK((round.B - Eigen::Matrix2d::Identity()).norm() < 1e-5);
  }
  // A rotated quadratic: 50 (x+y)^2 + 0.5 (x-y)^2 has eigenvalues 200 and 2 along
  // the diagonals, so B stretches along (1,-1) and shrinks along (1,1).
  const MetricFrame<2> rotated = mean_metric_frame<2>(square, *make_field("50*(x+y)^2+0.5*(x-y)^2"), nullptr);
  CHECK(rotated.stretch == doctest::Approx(10).epsilon(1e-6));
  const Vec2 d1 = Vec2(1, 1).normalized(), d2 = Vec2(1, -1).normalized();
  CHECK((rotated.B * d1).norm() == doctest::Approx(1 / std::sqrt(10.0)).epsilon(1e-6));
  CHECK((rotated.B * d2).norm() == doctest::Approx(std::sqrt(10.0)).epsilon(1e-6));
  // The cap.
  CHECK(mean_metric_frame<2>(square, *make_builtin_field("aniso100"), nullptr, 4).stretch ==
        doctest::Approx(4).epsilon(1e-9));
  // No curvature at all: identity.
  CHECK(mean_metric_frame<2>(square, *make_field("3*x-y"), nullptr).stretch == 1);
  // 3D: H = diag(2, 2, 0.02) (fig15): cells 10 times longer along z.
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const MetricFrame<3> f15 = mean_metric_frame<3>(cube, *make_builtin_field("fig15"), nullptr);
  CHECK(f15.stretch == doctest::Approx(10).epsilon(1e-9));
  CHECK(f15.B.determinant() == doctest::Approx(1).epsilon(1e-12));
  CHECK(f15.B(2, 2) == doctest::Approx(std::pow(10.0, 2.0 / 3)).epsilon(1e-9));
}

TEST_CASE("a field in a frame: values at B y, derivatives against finite differences") {
  MetricFrame<2> frame;
  frame.B << 0.8, 0.3, -0.2, 1.5;
  const auto f = make_builtin_field("sincos");
  const FieldInFrame<2> g(*f, frame);
  const double y[2] = {0.3, -0.4};
  const Vec2 x = frame.B * Vec2(y[0], y[1]);
  CHECK(g.value(y[0], y[1]) == doctest::Approx(f->value(x[0], x[1])).epsilon(1e-15));
  const double xs[1] = {y[0]}, ys[1] = {y[1]};
  double grad[3], hess[6];
  g.gradients(PointBatch{xs, ys, nullptr, 1}, grad);
  g.hessians(PointBatch{xs, ys, nullptr, 1}, hess);
  const double h = 1e-4;
  for (int a = 0; a < 2; ++a) {
    double p[2] = {y[0], y[1]}, m[2] = {y[0], y[1]};
    p[a] += h;
    m[a] -= h;
    CHECK(grad[a] == doctest::Approx((g.value(p[0], p[1]) - g.value(m[0], m[1])) / (2 * h)).epsilon(1e-7));
  }
  const auto v = [&](double dx, double dy) { return g.value(y[0] + dx, y[1] + dy); };
  CHECK(hess[0] == doctest::Approx((v(h, 0) - 2 * v(0, 0) + v(-h, 0)) / (h * h)).epsilon(1e-5));
  CHECK(hess[1] == doctest::Approx((v(0, h) - 2 * v(0, 0) + v(0, -h)) / (h * h)).epsilon(1e-5));
  CHECK(hess[3] == doctest::Approx((v(h, h) - v(h, -h) - v(-h, h) + v(-h, -h)) / (4 * h * h)).epsilon(1e-5));
  CHECK(grad[2] == 0);
  CHECK(hess[2] == 0);
}

TEST_CASE("a diagram in a frame is the same diagram: measures, centroids, energy") {
  MetricFrame<2> frame;
  frame.B << 0.5, 0.4, -0.1, 1.9;  // det 0.99: rescale to 1
  frame.B /= std::sqrt(frame.B.determinant());
  const Domain2 square = Domain2::box(Vec2(-1, -2), Vec2(3, 1));
  const std::optional<Domain2> framed = domain_in_frame<2>(square, frame);
  REQUIRE(framed);
  CHECK(framed->measure() == doctest::Approx(square.measure()).epsilon(1e-12));
  Random random(7);
  Points<2> q(2, 300);
  for (int i = 0; i < q.cols(); ++i) q.col(i) = random_point<2>(*framed, random);
  Eigen::VectorXd w(300);
  for (int i = 0; i < w.size(); ++i) w[i] = 0.01 * random.uniform();
  PowerDiagram2 in_frame, in_x;
  in_frame.compute(q, w, *framed);
  Points<2> p = q;
  Eigen::VectorXd wx = w;
  diagram_from_frame<2>(frame, p, wx);
  in_x.compute(p, wx, square);
  for (int i = 0; i < q.cols(); ++i) {
    CHECK(in_x.cell(i).measure == doctest::Approx(in_frame.cell(i).measure).epsilon(1e-9));
    if (!in_x.cell(i).empty)
      CHECK((in_x.cell(i).centroid - frame.B * in_frame.cell(i).centroid).norm() < 1e-9);
  }
  // Degree 6 integrates (cubic - plane)^2 exactly, whichever vertex each
  // cell's fan starts from in either frame.
  const auto f = make_builtin_field("cubic2");
  const FieldInFrame<2> g(*f, frame);
  EnergyOptions exact;
  exact.quadrature_degree = 6;
  CHECK(opd_energy<2>(p, wx, square, *f, nullptr, exact).energy ==
        doctest::Approx(opd_energy<2>(q, w, *framed, g, nullptr, exact).energy).epsilon(1e-9));
}
