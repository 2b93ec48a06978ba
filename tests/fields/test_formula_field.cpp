// FormulaField (muparser): syntax and semantics, error messages, batched and concurrent
// evaluation, finite-difference derivatives.
#include <doctest/doctest.h>

#include "fields/field_test_points.h"

#ifdef OPD_WITH_MUPARSER

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "opd/formula_field.h"
#include "test_support.h"

namespace {

using opd::test::kPi;

double eval(const std::string& formula, double x = 0, double y = 0, double z = 0) {
  return opd::FormulaField(formula).value(x, y, z);
}

// The message of the std::invalid_argument that constructing FormulaField(formula)
// throws, or "" if it does not throw (the checks then fail on the missing parts).
std::string construction_error(const std::string& formula) {
  try {
    opd::FormulaField field(formula);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

using opd::test::SamplePoints;
using opd::test::random_points;

}  // namespace

TEST_CASE("FormulaField: log is natural, log10, pow, min, max, pi, e") {
  CHECK(eval("log(100)") == doctest::Approx(std::log(100.0)).epsilon(1e-15));
  CHECK(eval("log(e)") == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(eval("ln(x)", 7.5) == doctest::Approx(std::log(7.5)).epsilon(1e-15));
  CHECK(eval("log10(1000)") == doctest::Approx(3.0).epsilon(1e-15));
  CHECK(eval("log2(8)") == doctest::Approx(3.0).epsilon(1e-15));
  CHECK(eval("pow(2,3)") == 8.0);
  CHECK(eval("pow(x,y)", 1.5, -2.5) == doctest::Approx(std::pow(1.5, -2.5)).epsilon(1e-15));
  CHECK(eval("min(3,x,2)", 1) == 1.0);
  CHECK(eval("min(3,x,2)", 5) == 2.0);
  CHECK(eval("max(x,y,z)", -1, 4, 2) == 4.0);
  CHECK(eval("pi") == kPi);  // to the last bit (muparser's own _pi has 13 digits only)
  CHECK(eval("_pi") == kPi);
  CHECK(eval("e") == std::exp(1.0));
  CHECK(eval("2^10") == 1024.0);
  CHECK(eval("x^2", -3) == 9.0);
  CHECK(eval("-x^2", 3) == -9.0);  // unary minus binds looser than ^
  CHECK(eval("2^3^2") == 512.0);   // ^ is right-associative
  CHECK(eval("1e-5*y^2", 0, 2) == doctest::Approx(4e-5).epsilon(1e-15));
  CHECK(eval("x > 0 ? x : -x", -2) == 2.0);
}

TEST_CASE("FormulaField: every documented function is available and means what it says") {
  const double x = 0.3, y = -0.6, z = 1.7;
  CHECK(eval("sin(x)+cos(y)+tan(z)", x, y, z) ==
        doctest::Approx(std::sin(x) + std::cos(y) + std::tan(z)).epsilon(1e-15));
  CHECK(eval("asin(x)+acos(y)+atan(z)", x, y, z) ==
        doctest::Approx(std::asin(x) + std::acos(y) + std::atan(z)).epsilon(1e-15));
  CHECK(eval("atan2(y,x)", x, y) == doctest::Approx(std::atan2(y, x)).epsilon(1e-15));
  CHECK(eval("sinh(x)+cosh(y)+tanh(z)", x, y, z) ==
        doctest::Approx(std::sinh(x) + std::cosh(y) + std::tanh(z)).epsilon(1e-15));
  CHECK(eval("asinh(x)+acosh(z)+atanh(y)", x, y, z) ==
        doctest::Approx(std::asinh(x) + std::acosh(z) + std::atanh(y)).epsilon(1e-14));
  CHECK(eval("exp(x)*sqrt(z)", x, y, z) == doctest::Approx(std::exp(x) * std::sqrt(z)).epsilon(1e-15));
  CHECK(eval("abs(y)", x, y) == 0.6);
  CHECK(eval("sign(y)", x, y) == -1.0);
  CHECK(eval("rint(z)", x, y, z) == 2.0);
  CHECK(eval("sum(x,y,z)", x, y, z) == doctest::Approx(x + y + z).epsilon(1e-15));
  CHECK(eval("avg(x,y,z)", x, y, z) == doctest::Approx((x + y + z) / 3).epsilon(1e-15));
}

TEST_CASE("FormulaField: malformed formulas throw at construction, naming position and token") {
  struct Case {
    const char* formula;
    int position;       // -1: muparser gives none
    const char* token;  // "": none expected in the message
  };
  const Case cases[] = {
      {"x^2+*y", 4, "*"},     // unexpected operator
      {"x+1)", 3, ")"},       // unbalanced: closing parenthesis
      {"(x+1", 5, ")"},       // unbalanced: missing parenthesis (position past the end)
      {"foo(x)", 0, "foo"},   // unknown function
      {"w+1", 0, "w"},        // unknown variable
      {"x*y+t", 4, "t"},      // unknown variable, later
      {"x+", 3, ""},          // trailing operator
      {"sin(x,y)", 7, "sin"}, // too many arguments
      {"sin()", 4, "sin"},    // too few arguments
      {"x y", 2, "y"},        // missing operator
      {"3x", 1, "x"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.formula);
    const std::string message = construction_error(c.formula);
    CAPTURE(message);
    CHECK(message.find(std::string("formula \"") + c.formula + "\"") != std::string::npos);
    CHECK(message.find("position " + std::to_string(c.position)) != std::string::npos);
    if (*c.token != '\0') CHECK(message.find(std::string("\"") + c.token + "\"") != std::string::npos);
  }
  CHECK(construction_error("x^2+*y").find("unexpected operator \"*\"") != std::string::npos);
  CHECK(construction_error("w+1").find("unknown variable or function \"w\"") != std::string::npos);

  CHECK(construction_error("").find("empty") != std::string::npos);
  CHECK(construction_error("   ").find("formula \"   \"") != std::string::npos);
  CHECK(construction_error("x=1").find("assignment") != std::string::npos);
  CHECK(construction_error("x,y").find("formula \"x,y\"") != std::string::npos);
  // Comparisons are not assignments.
  CHECK(eval("(x==1)+(x<=1)+(x>=1)+(x!=1)", 1) == 3.0);
}

TEST_CASE("FormulaField: description, analytic derivatives with the batch program only, 2D batches use z = 0") {
  const opd::FormulaField field("x+2*y+4*z");
  CHECK(field.description() == "x+2*y+4*z");
  CHECK(field.has_analytic_derivatives());
  CHECK_FALSE(opd::FormulaField("x+2*y+4*z", opd::FormulaField::Evaluation::kMuparser).has_analytic_derivatives());
  CHECK_FALSE(opd::FormulaField("x>0?x:2*y").has_analytic_derivatives());
  const double x[2] = {1, 2}, y[2] = {10, 20};
  double out[2];
  field.values({x, y, nullptr, 2}, out);
  CHECK(out[0] == 21.0);
  CHECK(out[1] == 42.0);
}

TEST_CASE("FormulaField: NaN and Inf propagate, evaluation does not throw") {
  const opd::FormulaField field("sqrt(x)/y");
  const double x[3] = {4, -1, 1}, y[3] = {2, 1, 0};
  double out[3];
  field.values({x, y, nullptr, 3}, out);
  CHECK(out[0] == 1.0);
  CHECK(std::isnan(out[1]));
  CHECK(std::isinf(out[2]));
}

TEST_CASE("FormulaField: a batch of 1000 points equals 1000 single-point evaluations") {
  const opd::FormulaField field("sin(pi*(x+0.5))*cos(pi*y) + exp(z)*x^3 - 1/(1+y^2)");
  const SamplePoints p = random_points(1000, 1.0, 21);
  std::vector<double> batch(p.size());
  field.values(p.batch3(), batch.data());
  for (int k = 0; k < p.size(); ++k) {
    CAPTURE(k);
    REQUIRE(batch[k] == field.value(p.x[k], p.y[k], p.z[k]));
  }
}

TEST_CASE("FormulaField: derivatives of a polynomial, exact by the batch program, by differences through muparser") {
  // f = x^3 y - 2 x y^2 z + z^4 + 3 x z. Tolerances relative to 1 + |exact|: the
  // batch program's 1e-13; muparser's finite differences gradient 1e-9, Hessian
  // 1e-6 (see ScalarField for the error model).
  for (const auto evaluation : {opd::FormulaField::Evaluation::kBatches, opd::FormulaField::Evaluation::kMuparser}) {
    const bool exact = evaluation == opd::FormulaField::Evaluation::kBatches;
    CAPTURE(exact);
    const opd::FormulaField field("x^3*y - 2*x*y^2*z + z^4 + 3*x*z", evaluation);
    CHECK(field.has_analytic_derivatives() == exact);
    const SamplePoints p = random_points(100, 1.0, 22);
    std::vector<double> g(3 * p.size()), h(6 * p.size());
    field.gradients(p.batch3(), g.data());
    field.hessians(p.batch3(), h.data());
    const double gradient_tolerance = exact ? 1e-13 : 1e-9, hessian_tolerance = exact ? 1e-13 : 1e-6;
    for (int k = 0; k < p.size(); ++k) {
      const double x = p.x[k], y = p.y[k], z = p.z[k];
      const double eg[3] = {3 * x * x * y - 2 * y * y * z + 3 * z, x * x * x - 4 * x * y * z,
                            -2 * x * y * y + 4 * z * z * z + 3 * x};
      const double eh[6] = {6 * x * y, -4 * x * z, 12 * z * z, 3 * x * x - 4 * y * z, -2 * y * y + 3, -4 * x * y};
      for (int a = 0; a < 3; ++a) CHECK(std::abs(g[3 * k + a] - eg[a]) < gradient_tolerance * (1 + std::abs(eg[a])));
      for (int a = 0; a < 6; ++a) CHECK(std::abs(h[6 * k + a] - eh[a]) < hessian_tolerance * (1 + std::abs(eh[a])));
    }
  }
}

TEST_CASE("FormulaField: concurrent evaluation equals single-thread evaluation") {
  const opd::FormulaField field("x^4+y^4+(x-3)^2+(y-3)^2 + sin(7*z)*x*y");
  const SamplePoints p = random_points(20000, 1.0, 23);
  std::vector<double> serial(p.size());
  field.values(p.batch3(), serial.data());

  // Each thread evaluates strided chunks of 50 points into its own slice of the output.
  const auto evaluate_chunks = [&](std::vector<double>& out, int first_chunk, int stride) {
    for (int start = first_chunk * 50; start < p.size(); start += stride * 50) {
      const int n = std::min(50, p.size() - start);
      field.values({&p.x[start], &p.y[start], &p.z[start], n}, &out[start]);
    }
  };

  SUBCASE("std::thread: four threads that all have OpenMP thread number 0") {
    std::vector<double> parallel(p.size(), -1);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { evaluate_chunks(parallel, t, 4); });
    for (std::thread& thread : threads) thread.join();
    CHECK(parallel == serial);
  }
#ifdef _OPENMP
  SUBCASE("OpenMP: 2 threads") {
    std::vector<double> parallel(p.size(), -1);
    const int chunks = (p.size() + 49) / 50;
#pragma omp parallel for num_threads(2) schedule(dynamic, 3)
    for (int c = 0; c < chunks; ++c) evaluate_chunks(parallel, c, chunks);
    CHECK(parallel == serial);
  }
  SUBCASE("OpenMP: more threads than omp_get_max_threads() at construction (pool growth)") {
    const opd::FormulaField late("x*y-z");  // pool sized now
    const int threads = omp_get_max_threads() + 5;
    std::vector<double> expected(p.size()), parallel(p.size(), -1);
    late.values(p.batch3(), expected.data());
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const int n = omp_get_num_threads();
      for (int start = t * 50; start < p.size(); start += n * 50) {
        const int m = std::min(50, p.size() - start);
        late.values({&p.x[start], &p.y[start], &p.z[start], m}, &parallel[start]);
      }
    }
    CHECK(parallel == expected);
  }
#endif
}

#endif  // OPD_WITH_MUPARSER
