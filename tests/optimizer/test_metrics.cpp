// Quality measures and approximation errors against closed forms.
#include <doctest/doctest.h>

#include <cmath>

#include "opd/builtin_fields.h"
#include "opd/formula_field.h"
#include "opd/metrics.h"
#include "opd/ovt.h"

using namespace opd;

TEST_CASE("cell metrics of square and cube cells match closed forms") {
  // A 2 x 2 grid of squares of side a = 1 on [0,2]^2.
  Points<2> sites(2, 4);
  sites << 0.5, 1.5, 0.5, 1.5, 0.5, 0.5, 1.5, 1.5;
  PowerDiagram2 d;
  d.compute(sites, Eigen::VectorXd(), Domain2::box(Vec2(0, 0), Vec2(2, 2)));
  // f = x^2 + y^2: H = 2I constant, so variation 0; shape ratio = diagonal in the
  // metric sqrt(2 * 2) over (a^2 * sqrt(det 2I))^(1/2) = 2 / sqrt(2) = sqrt(2);
  // modified area (1 * det 2I)^(1/4) a^2 = sqrt(2).
  const auto paraboloid = make_builtin_field("x2y2");
  const CellMetrics m = cell_metrics<2>(d, *paraboloid, nullptr);
  for (int i = 0; i < 4; ++i) {
    CHECK(m.hessian_variation[i] == doctest::Approx(0).epsilon(1e-9));
    CHECK(m.shape_ratio[i] == doctest::Approx(std::sqrt(2.0)).epsilon(1e-12));
    CHECK(m.modified_area[i] == doctest::Approx(std::sqrt(2.0)).epsilon(1e-12));
  }
  // f = x^3: H = diag(6x, 0), so ||H(x) - H(y)||_F = 6 |x - y|, max 6 over a unit cell.
  const FormulaField cubic("x^3");
  const CellMetrics c = cell_metrics<2>(d, cubic, nullptr);
  for (int i = 0; i < 4; ++i) CHECK(c.hessian_variation[i] == doctest::Approx(6.0).epsilon(1e-6));
  // A density scales the modified area by rhobar^(d/(d+2)): rho = 16 gives 16^(1/2) = 4.
  const FormulaField sixteen("16");
  CHECK(cell_metrics<2>(d, *paraboloid, &sixteen).modified_area[0] == doctest::Approx(4 * std::sqrt(2.0)));
  // Unit cube, f = x^2 + y^2 + z^2 (H = 2I): shape ratio sqrt(2*3) / (sqrt 8)^(1/3) = sqrt(6/2) = sqrt 3.
  Points<3> one(3, 1);
  one << 0.5, 0.5, 0.5;
  PowerDiagram3 d3;
  d3.compute(one, Eigen::VectorXd(), Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  const auto sphere = make_builtin_field("aniso:1,1,1");
  const CellMetrics m3 = cell_metrics<3>(d3, *sphere, nullptr);
  CHECK(m3.shape_ratio[0] == doctest::Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(m3.modified_area[0] == doctest::Approx(std::pow(8.0, 0.2)).epsilon(1e-12));  // (det 2I)^(1/5)
}

TEST_CASE("approximation errors: OPD best fit and OVT tangent planes on one cell") {
  Points<2> one(2, 1);
  one << 0.5, 0.5;
  const Domain2 square = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  PowerDiagram2 d;
  d.compute(one, Eigen::VectorXd(), square);
  const FormulaField x2("x^2");
  const auto r = opd_energy<2>(WeightedSites<2>(one, Eigen::VectorXd()), square, x2, nullptr);
  const ApproximationErrors e = opd_errors<2>(d, r.fit, x2, nullptr);
  // L2^2 is the OPD energy 1/180. L1 = integral |x^2 - x + 1/6|: with u = x - 1/2
  // and s^2 = 1/12 the residual is u^2 - s^2, so L1 = 2 * (4/3) s^3 = 1/(9 sqrt 3);
  // the kink at u = +-s limits the quadrature's accuracy, hence the high degree.
  CHECK(e.l2 * e.l2 == doctest::Approx(1.0 / 180).epsilon(1e-12));
  const ApproximationErrors fine = opd_errors<2>(d, r.fit, x2, nullptr, 40);
  CHECK(fine.l1 == doctest::Approx(1 / (9 * std::sqrt(3.0))).epsilon(2e-3));
  // Tangent plane of x^2 at x = 1/2: x^2 - (x - 1/4) = (x - 1/2)^2 >= 0, L1 = 1/12, L2^2 = 1/80.
  const ApproximationErrors t = ovt_errors<2>(d, one, x2, nullptr);
  CHECK(t.l1 == doctest::Approx(1.0 / 12).epsilon(1e-12));
  CHECK(t.l2 * t.l2 == doctest::Approx(1.0 / 80).epsilon(1e-12));
  // ... which is also the OVT energy of that cell.
  CHECK(ovt_energy<2>(d, one, x2) == doctest::Approx(1.0 / 12).epsilon(1e-12));
}

TEST_CASE("summaries count, bin and describe the finite values") {
  const Summary s = summarize({1, 2, 3, 4, std::nan(""), 5}, 4);
  CHECK(s.count == 5);
  CHECK(s.mean == doctest::Approx(3));
  CHECK(s.stddev == doctest::Approx(std::sqrt(2.0)));
  CHECK(s.min == 1);
  CHECK(s.max == 5);
  CHECK(s.histogram == std::vector<int>{1, 1, 1, 2});
}
