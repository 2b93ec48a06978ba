// The batch program of a formula (kernel/fields/internal/opd/batch_formula.h) against muparser,
// point by point (FormulaField::Evaluation::kMuparser), and against closed forms.
#ifdef OPD_WITH_MUPARSER
#include "opd/batch_formula.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "fields/field_test_points.h"
#include "opd/formula_field.h"

using opd::FormulaField;
using opd::PointBatch;
using opd::test::random_points;
using opd::test::SamplePoints;

namespace {

// The largest difference of the two evaluations over the batch, in units of the
// largest muparser value (NaN where exactly one of the two is NaN).
double worst_relative_difference(const FormulaField& batched, const FormulaField& reference,
                                 const PointBatch& batch) {
  std::vector<double> a(batch.size), b(batch.size);
  batched.values(batch, a.data());
  reference.values(batch, b.data());
  double worst = 0, largest = 0;
  for (int k = 0; k < batch.size; ++k) {
    if (std::isnan(a[k]) != std::isnan(b[k])) return std::numeric_limits<double>::quiet_NaN();
    if (std::isfinite(b[k])) largest = std::max(largest, std::abs(b[k]));
    if (std::isnan(a[k]) || a[k] == b[k]) continue;
    worst = std::max(worst, std::abs(a[k] - b[k]));
  }
  return worst == 0 ? 0 : worst / largest;
}

// Both evaluations of `formula` over 3D and 2D batches of every length around the
// program's chunk (64 points), and over a whole batch of 1000.
double worst_over_batches(const std::string& formula) {
  const FormulaField batched(formula), reference(formula, FormulaField::Evaluation::kMuparser);
  CHECK(batched.evaluates_batches());
  CHECK(!reference.evaluates_batches());
  const SamplePoints p = random_points(1000, 1.3, 21);
  double worst = 0;
  for (int size : {1, 2, 63, 64, 65, 129, 1000}) {
    for (const double* z : {p.z.data(), static_cast<const double*>(nullptr)}) {
      const double w = worst_relative_difference(batched, reference, PointBatch{p.x.data(), p.y.data(), z, size});
      if (std::isnan(w)) return w;
      worst = std::max(worst, w);
    }
  }
  return worst;
}

double value_at(const std::string& formula, double x = 0, double y = 0, double z = 0) {
  const FormulaField field(formula);
  double out = 0;
  field.values(PointBatch{&x, &y, &z, 1}, &out);
  return out;
}

}  // namespace

TEST_CASE("batch formulas: bit for bit muparser's on polynomials, affine terms and glibc's functions") {
  // muparser folds constants and affine terms (pi*(x+0.5) is x*pi + pi*0.5) and
  // takes x^2..x^4 as products; the program folds the same way.
  for (const char* formula :
       {"100*x^2+y^2", "x^2+y^2", "x*y", "x^4+y^4", "x^3+y^3", "pi*(x+0.5)", "x*3*7", "(x+1)*2-3", "4*x/2", "x/3/7",
        "x+x", "x*x", "2*x+3*y-z", "-x^2", "2^-x", "-2^2*x", "x^2^0.5", "x - -y", "+x", "min(x,y,z)", "max(x,0.5,y)",
        "pow(x,2)", "exp(-x^2-y^2)", "sqrt(x^2+y^2+0.01)", "log(1+x^2)", "ln(2+x)+log10(2+y)+log2(2+z)",
        "tanh(10*(x-y))", "1/(1+25*x^2)", "abs(x)+abs(y)", "x^5", "e^x", "2e-3*x", ".5*x+5.*y", "atan(y/x)", "x^0",
        "x^1*y", "z", "x+y+z", "1e3*x*1e-3", "sin(0.5)*x", "0.1*x*3", "((x))", "x^-2", "tan(x)+asin(x/2)+acos(y/2)",
        "sinh(x)*cosh(y)+asinh(z)+acosh(2+x)+atanh(y/2)", "_pi*x+_e", "(5*x+7)/3", "0.7*(y-0.3)/1.9+z*0.1*0.3"}) {
    const std::string text = formula;
    CAPTURE(text);
    CHECK(worst_over_batches(text) == 0);
  }
}

TEST_CASE("batch formulas: sin and cos, and powers of non-variable bases, within a few ulp of muparser's") {
  for (const char* formula : {"sin(pi*(x+0.5))*cos(pi*y)", "sin(3*x)*y^2", "cos(x*y)+sin(z)", "(x-0.3)^2*(y+0.2)^3",
                              "(x*y)^2", "(x+y)^4-(x-y)^3"}) {
    const std::string text = formula;
    CAPTURE(text);
    const double worst = worst_over_batches(text);
    CHECK(worst <= 4e-15);
  }
}

TEST_CASE("batch formulas: precedence and associativity, against closed forms") {
  CHECK(value_at("-x^2", 3) == -9);
  CHECK(value_at("-2^2") == -4);
  CHECK(value_at("2^-x", 3) == 0.125);
  CHECK(value_at("2^3^2") == 512);  // right-associative
  CHECK(value_at("x^y^z", 2, 3, 2) == 512);
  CHECK(value_at("2-3-4") == -5);  // left-associative
  CHECK(value_at("x-y-z", 2, 3, 4) == -5);
  CHECK(value_at("x/y/z", 64, 4, 8) == 2);
  CHECK(value_at("x+y*z^2", 1, 2, 3) == 19);
  CHECK(value_at("-(x+y)*z", 1, 2, 3) == -9);
  CHECK(value_at("x*-y", 2, 3) == -6);
  CHECK(value_at("min(x,y,z)", 3, 1, 2) == 1);
  CHECK(value_at("max(x,y,z)", 3, 1, 2) == 3);
  CHECK(value_at("pow(x,y)", 2, 10) == 1024);
  CHECK(value_at("sqrt(x)+abs(y)", 16, -3) == 7);
  CHECK(value_at(" x * ( y + 1 ) ", 2, 3) == 8);
  CHECK(FormulaField("-x^2").evaluates_batches());
}

TEST_CASE("batch formulas: NaN and infinities as muparser gives them") {
  const double nan = std::nan("");
  struct Case {
    const char* formula;
    double x, y;
  };
  for (const Case& c : {Case{"sqrt(x)", -1, 0}, Case{"1/x", 0, 0}, Case{"-1/x", 0, 0}, Case{"log(x)", 0, 0},
                        Case{"min(x,y)", nan, 1}, Case{"min(x,y)", 1, nan}, Case{"max(x,y)", nan, 1},
                        Case{"max(x,y)", 1, nan}, Case{"x*0", HUGE_VAL, 0}, Case{"exp(x)", 1000, 0},
                        Case{"x^2+y", nan, 1}}) {
    const std::string text = c.formula;
    CAPTURE(text);
    CAPTURE(c.x);
    CAPTURE(c.y);
    const FormulaField batched(c.formula), reference(c.formula, FormulaField::Evaluation::kMuparser);
    CHECK(batched.evaluates_batches());
    const double z = 0;
    double a = 0, b = 0;
    batched.values(PointBatch{&c.x, &c.y, &z, 1}, &a);
    reference.values(PointBatch{&c.x, &c.y, &z, 1}, &b);
    CHECK((std::isnan(a) ? std::isnan(b) : a == b));
  }
  CHECK(std::isnan(value_at("sqrt(x)", -1)));
  CHECK(value_at("1/x", 0) == HUGE_VAL);
  CHECK(value_at("log(x)", 0) == -HUGE_VAL);
  // std::min(running, next): a NaN first stays, a NaN later is passed over.
  CHECK(std::isnan(value_at("min(x,y)", nan, 1)));
  CHECK(value_at("min(x,y)", 1, nan) == 1);
}

TEST_CASE("batch formulas: what the program does not know stays with muparser") {
  for (const char* formula : {"x>0?1:2", "sum(x,y)", "avg(x,y)", "sign(x)", "rint(x)", "atan2(y,x)", "x<y",
                              "x>0 && y>0", "x==y"}) {
    const std::string text = formula;
    CAPTURE(text);
    CHECK(opd::BatchFormula::compile(text) == nullptr);
    CHECK(!FormulaField(formula).evaluates_batches());
  }
  CHECK(value_at("x>0?1:2", 0.5) == 1);
  CHECK(value_at("x>0?1:2", -0.5) == 2);
  CHECK(value_at("atan2(y,x)", -1, 0) == doctest::Approx(M_PI));
  // Nested deeper than the compiler recurses (200 levels), or more pending
  // operands than the program's stack (24): muparser evaluates, the same values.
  std::string deep = "x";
  for (int k = 0; k < 250; ++k) deep = "(" + deep + ")";
  CHECK(opd::BatchFormula::compile(deep) == nullptr);
  CHECK(value_at(deep, 0.75) == 0.75);
  std::string wide = "x";
  double expected = 0.5;
  for (int k = 0; k < 30; ++k) {
    wide = (k % 2 ? "y+sin(" : "x*cos(") + wide + ")";
    expected = k % 2 ? 0.25 + std::sin(expected) : 0.5 * std::cos(expected);
  }
  CHECK(opd::BatchFormula::compile(wide) == nullptr);
  CHECK(value_at(wide, 0.5, 0.25) == doctest::Approx(expected).epsilon(1e-14));
}
#endif

#ifdef OPD_WITH_MUPARSER
TEST_CASE("batch formulas: exact derivatives against muparser's finite differences, for every operation") {
  // Points in [0.2, 0.9]^3, where every function here is smooth.
  SamplePoints p = random_points(200, 0.35, 31);
  for (int k = 0; k < p.size(); ++k) p.x[k] += 0.55, p.y[k] += 0.55, p.z[k] += 0.55;
  for (const char* formula :
       {"x^2*y-3*x*z^3+y^4", "-x^2+y", "sin(2*x)*cos(3*y)+tan(z)", "asin(x)*acos(y)+atan(z/2)",
        "sinh(x)*cosh(y)+tanh(2*z)", "asinh(x)+acosh(1.5+y)+atanh(z/2)", "exp(-x^2-y^2)*log(1+z)",
        "log10(x)+log2(y)+ln(z)", "sqrt(x^2+y^2+z^2)", "abs(x-0.55)*y", "x/y+y/(z+x)", "x^y", "pow(y,2.5)*z",
        "2^(x*y)", "(x+z)^y", "min(x,y)*z+max(y^2,z)", "1/(1+25*(x-0.5)^2)", "(x*y*z)^3+x^4", "pi*(x+0.5)*e"}) {
    const std::string text = formula;
    CAPTURE(text);
    const FormulaField exact(text), reference(text, FormulaField::Evaluation::kMuparser);
    REQUIRE(exact.has_analytic_derivatives());
    for (const PointBatch& batch : {p.batch3(), p.batch2()}) {
      std::vector<double> ga(3 * p.size()), gf(3 * p.size()), ha(6 * p.size()), hf(6 * p.size());
      exact.gradients(batch, ga.data());
      reference.gradients(batch, gf.data());
      exact.hessians(batch, ha.data());
      reference.hessians(batch, hf.data());
      double worst_gradient = 0, worst_hessian = 0;
      for (std::size_t k = 0; k < ga.size(); ++k)
        worst_gradient = std::max(worst_gradient, std::abs(ga[k] - gf[k]) / (1 + std::abs(ga[k])));
      for (std::size_t k = 0; k < ha.size(); ++k)
        worst_hessian = std::max(worst_hessian, std::abs(ha[k] - hf[k]) / (1 + std::abs(ha[k])));
      CHECK(worst_gradient <= 1e-7);
      CHECK(worst_hessian <= 1e-4);
    }
  }
}

TEST_CASE("batch formulas: exact derivatives against closed forms") {
  SamplePoints p = random_points(100, 0.4, 32);
  for (int k = 0; k < p.size(); ++k) p.x[k] += 1, p.y[k] += 1;  // x, y in [0.6, 1.4]
  struct Case {
    const char* formula;
    // gradient (3) and Hessian (xx yy zz xy xz yz) at (x, y, z)
    void (*exact)(double x, double y, double z, double* g, double* h);
  };
  const Case cases[] = {
      {"x*y*z", [](double x, double y, double z, double* g, double* h) {
         const double gg[3] = {y * z, x * z, x * y}, hh[6] = {0, 0, 0, z, y, x};
         std::copy(gg, gg + 3, g), std::copy(hh, hh + 6, h);
       }},
      {"x^y", [](double x, double y, double, double* g, double* h) {
         const double v = std::pow(x, y), l = std::log(x);
         const double gg[3] = {y * v / x, v * l, 0};
         const double hh[6] = {y * (y - 1) * v / (x * x), v * l * l, 0, v / x * (1 + y * l), 0, 0};
         std::copy(gg, gg + 3, g), std::copy(hh, hh + 6, h);
       }},
      {"x/y", [](double x, double y, double, double* g, double* h) {
         const double gg[3] = {1 / y, -x / (y * y), 0}, hh[6] = {0, 2 * x / (y * y * y), 0, -1 / (y * y), 0, 0};
         std::copy(gg, gg + 3, g), std::copy(hh, hh + 6, h);
       }},
      {"sin(x*y)", [](double x, double y, double, double* g, double* h) {
         const double s = std::sin(x * y), c = std::cos(x * y);
         const double gg[3] = {y * c, x * c, 0}, hh[6] = {-y * y * s, -x * x * s, 0, c - x * y * s, 0, 0};
         std::copy(gg, gg + 3, g), std::copy(hh, hh + 6, h);
       }},
  };
  for (const Case& c : cases) {
    const std::string text = c.formula;
    CAPTURE(text);
    const FormulaField field(text);
    std::vector<double> g(3 * p.size()), h(6 * p.size());
    field.gradients(p.batch3(), g.data());
    field.hessians(p.batch3(), h.data());
    for (int k = 0; k < p.size(); ++k) {
      double eg[3], eh[6];
      c.exact(p.x[k], p.y[k], p.z[k], eg, eh);
      for (int a = 0; a < 3; ++a) CHECK(g[3 * k + a] == doctest::Approx(eg[a]).epsilon(1e-13).scale(1));
      for (int a = 0; a < 6; ++a) CHECK(h[6 * k + a] == doctest::Approx(eh[a]).epsilon(1e-13).scale(1));
    }
  }
  // On the plane z = 0 the z components are 0, whatever the formula does with z.
  const FormulaField mixed("x*z+y*z^2+x*y");
  std::vector<double> g(3 * p.size()), h(6 * p.size());
  mixed.gradients(p.batch2(), g.data());
  mixed.hessians(p.batch2(), h.data());
  for (int k = 0; k < p.size(); ++k) {
    CHECK(g[3 * k] == p.y[k]);
    CHECK(g[3 * k + 1] == p.x[k]);
    CHECK(g[3 * k + 2] == 0);
    CHECK(h[6 * k + 3] == 1);
    CHECK((h[6 * k + 2] == 0 && h[6 * k + 4] == 0 && h[6 * k + 5] == 0));
  }
}
#endif
