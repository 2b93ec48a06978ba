// Subdivided cell rules and the refining reference energy on fields that are
// smooth only piecewise (images, P1 data).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "opd/energy.h"
#include "opd/formula_field.h"
#include "opd/image_field.h"
#include "opd/quadrature.h"
#include "opd/reference_energy.h"
#include "test_support.h"

using namespace opd;

namespace {

// Integral over the reference triangle / tetrahedron of a^i b^j c^k:
// i! j! k! / (i + j + k + D)! times D! (the rules' weights sum to 1).
double sq_monomial_mean(int dimension, int i, int j, int k) {
  auto fact = [](int n) {
    double r = 1;
    for (int m = 2; m <= n; ++m) r *= m;
    return r;
  };
  return fact(i) * fact(j) * fact(k) * fact(dimension) / fact(i + j + k + dimension);
}

double sq_apply(const SimplexRule& r, int dimension, int i, int j, int k) {
  double s = 0;
  for (int q = 0; q < r.size(); ++q)
    s += r.weight[q] * std::pow(r.a[q], i) * std::pow(r.b[q], j) * (dimension == 3 ? std::pow(r.c[q], k) : (k == 0 ? 1 : 0));
  return s;
}

}  // namespace

TEST_CASE("subdivided rules: exact to the base degree, interior, positive, converging on a kink") {
  for (int dimension : {2, 3}) {
    const SimplexRule& base = dimension == 2 ? triangle_rule(4) : tetrahedron_rule(4);
    for (int levels : {1, 2}) {
      const SimplexRule& r = subdivided_rule(base, dimension, levels);
      CHECK(&subdivided_rule(base, dimension, levels) == &r);  // built once
      CHECK(r.size() == base.size() * int(std::pow(dimension == 2 ? 4 : 8, levels)));
      CHECK(r.degree == base.degree);
      double sum = 0;
      for (int q = 0; q < r.size(); ++q) {
        sum += r.weight[q];
        CHECK(r.weight[q] > 0);
        const double c = dimension == 3 ? r.c[q] : 0.0;
        CHECK((r.a[q] > 0 && r.b[q] > 0 && c >= 0 && r.a[q] + r.b[q] + c < 1));
      }
      CHECK(sum == doctest::Approx(1).epsilon(1e-14));
      for (int i = 0; i <= 4; ++i)
        for (int j = 0; i + j <= 4; ++j)
          for (int k = 0; i + j + k <= 4 && (dimension == 3 || k == 0); ++k)
            CHECK(sq_apply(r, dimension, i, j, k) == doctest::Approx(sq_monomial_mean(dimension, i, j, k)).epsilon(1e-13));
    }
  }
  // |a - 1/3| on the triangle: the error of the subdivided rule falls with the children's size.
  const SimplexRule& base = triangle_rule(4);
  auto kink = [](const SimplexRule& r) {
    double s = 0;
    for (int q = 0; q < r.size(); ++q) s += r.weight[q] * std::abs(r.a[q] - 1.0 / 3);
    return s;
  };
  // E|a - t| under the density 2 (1 - a) of a on the triangle: t^2 - t^3/3 + (1 - t)^3/3.
  const double t = 1.0 / 3;
  const double exact = t * t - t * t * t / 3 + std::pow(1 - t, 3) / 3;
  double previous = std::abs(kink(base) - exact);
  for (int levels = 1; levels <= 4; ++levels) {
    const double err = std::abs(kink(subdivided_rule(base, 2, levels)) - exact);
    CHECK(err < 0.5 * previous);
    previous = err;
  }
  CHECK_THROWS_AS(subdivided_rule(base, 2, kMaxSubdivision + 1), std::invalid_argument);
  CHECK_THROWS_AS(subdivided_rule(base, 4, 1), std::invalid_argument);
}

TEST_CASE("reference energy of an image field: refined, within 1% of the closed-form f, estimate honest") {
  // A 64 x 64 image of a sharp ridge: large cells alias on it.
  const int w = 64;
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  const std::string formula = "0.5+0.4*tanh((x+0.3*y-0.55)/0.02)";
  const FormulaField analytic(formula);
  GrayImage im{w, w, {}};
  for (int j = 0; j < w; ++j)
    for (int i = 0; i < w; ++i) im.value.push_back(analytic.value((i + 0.5) / w, 1 - (j + 0.5) / w));
  const ImageField f(im, box, "ridge");
  const Domain2 domain = Domain2::box(box.lo, box.hi);
  const auto s = opd::test::jittered<2>(3, 0, 1, 5, 0.0);
  PowerDiagram<2> diagram;
  diagram.compute(s.positions, s.weights, domain);
  const ReferenceEnergy<2> image_energy = reference_energy<2>(diagram, s.positions, f, nullptr, 1);
  CHECK(image_energy.subdivision >= 1);
  // The image's interpolant itself, integrated far more finely (level 5 of degree 10).
  EnergyOptions fine;
  fine.quadrature_degree = 10;
  fine.subdivision = 5;
  fine.gradient = false;
  fine.threads = 1;
  EnergyResult<2> truth;
  EnergyEvaluator<2>().evaluate(diagram, s.positions, f, nullptr, fine, truth);
  CAPTURE(image_energy.cells.energy);
  CAPTURE(truth.energy);
  CAPTURE(image_energy.error);
  CHECK(std::abs(image_energy.cells.energy - truth.energy) <= std::max(image_energy.error, 1e-3 * truth.energy));
  // And the data are the closed form's samples: within 1% of its energy.
  EnergyResult<2> closed;
  EnergyEvaluator<2>().evaluate(diagram, s.positions, analytic, nullptr, fine, closed);
  CHECK(image_energy.cells.energy == doctest::Approx(closed.energy).epsilon(0.01));
  // The unrefined degree-10 rule alone was off by more than its own estimate claims is possible here.
  EnergyOptions plain = fine;
  plain.subdivision = 0;
  EnergyResult<2> coarse;
  EnergyEvaluator<2>().evaluate(diagram, s.positions, f, nullptr, plain, coarse);
  MESSAGE("degree 10 unrefined: " << coarse.energy << ", refined (level " << image_energy.subdivision
                                  << "): " << image_energy.cells.energy << " +- " << image_energy.error << ", fine: " << truth.energy);
}

TEST_CASE("reference energy of a smooth field is not refined") {
  const FormulaField f("x^2+y^3");
  const Domain2 domain = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  const auto s = opd::test::jittered<2>(3, 0, 1, 5, 0.0);
  PowerDiagram<2> diagram;
  diagram.compute(s.positions, s.weights, domain);
  CHECK(reference_energy<2>(diagram, s.positions, f, nullptr, 1).subdivision == 0);
}
