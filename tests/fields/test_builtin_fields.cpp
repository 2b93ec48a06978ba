// Built-in fields: closed forms written out again here, finite differences of the
// built-ins' own values, and (with muparser) FormulaField on the same formula text.
#include <doctest/doctest.h>

#include "fields/field_test_points.h"

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "opd/builtin_fields.h"
#include "test_support.h"

#ifdef OPD_WITH_MUPARSER
#include "opd/formula_field.h"
#endif

namespace {

using opd::test::kPi;

struct Derivatives {
  double value;
  double g[3];
  double h[6];  // xx yy zz xy xz yz
};

using ClosedForm = std::function<Derivatives(double, double, double)>;

// Independent closed forms, written from the formulas with std::pow and without the
// library's operation order.
const std::map<std::string, ClosedForm>& closed_forms() {
  static const std::map<std::string, ClosedForm> forms = {
      {"x2y2", [](double x, double y, double) {
         return Derivatives{std::pow(x, 2) + std::pow(y, 2), {2 * x, 2 * y, 0}, {2, 2, 0, 0, 0, 0}};
       }},
      {"x4y4", [](double x, double y, double) {
         return Derivatives{std::pow(x, 4) + std::pow(y, 4), {4 * std::pow(x, 3), 4 * std::pow(y, 3), 0},
                            {12 * std::pow(x, 2), 12 * std::pow(y, 2), 0, 0, 0, 0}};
       }},
      {"xy", [](double x, double y, double) { return Derivatives{x * y, {y, x, 0}, {0, 0, 0, 1, 0, 0}}; }},
      {"aniso100", [](double x, double y, double) {
         return Derivatives{100 * std::pow(x, 2) + std::pow(y, 2), {200 * x, 2 * y, 0}, {200, 2, 0, 0, 0, 0}};
       }},
      {"quartic_shift", [](double x, double y, double) {
         return Derivatives{std::pow(x, 4) + std::pow(y, 4) + std::pow(x - 3, 2) + std::pow(y - 3, 2),
                            {4 * std::pow(x, 3) + 2 * x - 6, 4 * std::pow(y, 3) + 2 * y - 6, 0},
                            {12 * x * x + 2, 12 * y * y + 2, 0, 0, 0, 0}};
       }},
      {"sincos", [](double x, double y, double) {
         const double a = kPi * (x + 0.5), b = kPi * y, p2 = kPi * kPi;
         return Derivatives{std::sin(a) * std::cos(b),
                            {kPi * std::cos(a) * std::cos(b), -kPi * std::sin(a) * std::sin(b), 0},
                            {-p2 * std::sin(a) * std::cos(b), -p2 * std::sin(a) * std::cos(b), 0,
                             -p2 * std::cos(a) * std::sin(b), 0, 0}};
       }},
      {"cubic2", [](double x, double y, double) {
         return Derivatives{std::pow(x, 3) + std::pow(y, 3), {3 * x * x, 3 * y * y, 0}, {6 * x, 6 * y, 0, 0, 0, 0}};
       }},
      {"fig14", [](double x, double y, double) {
         return Derivatives{x * x + 1e-5 * y * y + std::pow(y, 4), {2 * x, 2e-5 * y + 4 * std::pow(y, 3), 0},
                            {2, 2e-5 + 12 * y * y, 0, 0, 0, 0}};
       }},
      {"radial3", [](double x, double y, double z) {
         const double r = std::hypot(x, y, z), r3 = r * r * r;
         return Derivatives{r, {x / r, y / r, z / r},
                            {1 / r - x * x / r3, 1 / r - y * y / r3, 1 / r - z * z / r3, -x * y / r3,
                             -x * z / r3, -y * z / r3}};
       }},
      {"cubic3", [](double x, double y, double z) {
         return Derivatives{std::pow(x, 3) + std::pow(y, 3) + std::pow(z, 3), {3 * x * x, 3 * y * y, 3 * z * z},
                            {6 * x, 6 * y, 6 * z, 0, 0, 0}};
       }},
      {"fig15", [](double x, double y, double z) {
         return Derivatives{x * x + y * y + 0.01 * z * z, {2 * x, 2 * y, 0.02 * z}, {2, 2, 0.02, 0, 0, 0}};
       }},
      {"paper_density", [](double x, double y, double) {
         // rho = 1/(s^2 + a), s = x^2 + y^2; differentiate u = s^2 + a by hand.
         const double s = x * x + y * y, u = s * s + 0.001;
         const double ux = 4 * x * s, uy = 4 * y * s;
         const double uxx = 4 * s + 8 * x * x, uyy = 4 * s + 8 * y * y, uxy = 8 * x * y;
         const auto second = [u](double uij, double ui, double uj) { return 2 * ui * uj / (u * u * u) - uij / (u * u); };
         return Derivatives{1 / u, {-ux / (u * u), -uy / (u * u), 0},
                            {second(uxx, ux, ux), second(uyy, uy, uy), 0, second(uxy, ux, uy), 0, 0}};
       }},
      {"paper_density3", [](double x, double y, double z) {
         const double s = x * x + y * y + z * z, u = s * s + 0.001;
         const double ux = 4 * x * s, uy = 4 * y * s, uz = 4 * z * s;
         const auto second = [u](double uij, double ui, double uj) { return 2 * ui * uj / (u * u * u) - uij / (u * u); };
         return Derivatives{1 / u, {-ux / (u * u), -uy / (u * u), -uz / (u * u)},
                            {second(4 * s + 8 * x * x, ux, ux), second(4 * s + 8 * y * y, uy, uy),
                             second(4 * s + 8 * z * z, uz, uz), second(8 * x * y, ux, uy), second(8 * x * z, ux, uz),
                             second(8 * y * z, uy, uz)}};
       }},
  };
  return forms;
}

using opd::test::SamplePoints;
using opd::test::random_points;

// |a - b| relative to max(|a|, |b|, floor).
double relative_error(double a, double b, double floor = 1.0) {
  return std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor});
}

// Domain on which to test each field (the paper's), so magnitudes are realistic.
double half_width(const std::string& name) { return name == "quartic_shift" ? 10.0 : 1.0; }

}  // namespace

TEST_CASE("builtin_field_names lists the paper's fields in order") {
  const std::vector<std::string> expected = {"x2y2",   "x4y4",   "xy",    "aniso100",      "quartic_shift",
                                             "sincos", "cubic2", "fig14", "radial3",       "cubic3",
                                             "fig15",  "paper_density", "paper_density3"};
  CHECK(opd::builtin_field_names() == expected);
  CHECK(closed_forms().size() == expected.size());
}

TEST_CASE("built-ins: description is the formula, derivatives are analytic") {
  const std::map<std::string, std::string> formulas = {
      {"x2y2", "x^2+y^2"},
      {"x4y4", "x^4+y^4"},
      {"xy", "x*y"},
      {"aniso100", "100*x^2+y^2"},
      {"quartic_shift", "x^4+y^4+(x-3)^2+(y-3)^2"},
      {"sincos", "sin(pi*(x+0.5))*cos(pi*y)"},
      {"cubic2", "x^3+y^3"},
      {"fig14", "x^2+1e-5*y^2+y^4"},
      {"radial3", "sqrt(x^2+y^2+z^2)"},
      {"cubic3", "x^3+y^3+z^3"},
      {"fig15", "x^2+y^2+0.01*z^2"},
      {"paper_density", "1/((x^2+y^2)^2+0.001)"},
      {"paper_density3", "1/((x^2+y^2+z^2)^2+0.001)"},
  };
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    CHECK(field->has_analytic_derivatives());
    CHECK(field->description() == formulas.at(name));
    CHECK(opd::builtin_formula(name) == formulas.at(name));
  }
}

TEST_CASE("built-ins match the closed forms at random points") {
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    const ClosedForm& exact = closed_forms().at(name);
    const SamplePoints p = random_points(25, half_width(name), 11);
    std::vector<double> v(p.size()), g(3 * p.size()), h(6 * p.size());
    field->values(p.batch3(), v.data());
    field->gradients(p.batch3(), g.data());
    field->hessians(p.batch3(), h.data());
    for (int k = 0; k < p.size(); ++k) {
      const Derivatives e = exact(p.x[k], p.y[k], p.z[k]);
      CHECK(relative_error(v[k], e.value, 1e-300) < 1e-13);
      // Derivatives relative to the size of the whole gradient / Hessian.
      double gscale = 1, hscale = 1;
      for (double t : e.g) gscale = std::max(gscale, std::abs(t));
      for (double t : e.h) hscale = std::max(hscale, std::abs(t));
      for (int a = 0; a < 3; ++a) CHECK(std::abs(g[3 * k + a] - e.g[a]) < 1e-13 * gscale);
      for (int a = 0; a < 6; ++a) CHECK(std::abs(h[6 * k + a] - e.h[a]) < 1e-13 * hscale);
    }
  }
}

TEST_CASE("built-ins: analytic derivatives match central differences of their values") {
  // Gradient from values with step 1e-5 (error ~1e-10 relative), Hessian from the
  // analytic gradients with step 1e-6 (error ~1e-10): independent of each other and of
  // the library's own finite differences.
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    const SamplePoints p = random_points(20, half_width(name), 12);
    std::vector<double> g(3 * p.size()), h(6 * p.size());
    field->gradients(p.batch3(), g.data());
    field->hessians(p.batch3(), h.data());
    for (int k = 0; k < p.size(); ++k) {
      const double point[3] = {p.x[k], p.y[k], p.z[k]};
      double gscale = 1, hscale = 1;
      for (int a = 0; a < 3; ++a) gscale = std::max(gscale, std::abs(g[3 * k + a]));
      for (int a = 0; a < 6; ++a) hscale = std::max(hscale, std::abs(h[6 * k + a]));
      double gradient_fd[3][3];  // [axis of difference][gradient component]
      for (int a = 0; a < 3; ++a) {
        const double step = 1e-5 * std::max(1.0, std::abs(point[a]));
        double plus[3] = {point[0], point[1], point[2]}, minus[3] = {point[0], point[1], point[2]};
        plus[a] += step;
        minus[a] -= step;
        const double fd = (field->value(plus[0], plus[1], plus[2]) - field->value(minus[0], minus[1], minus[2])) /
                          (plus[a] - minus[a]);
        CHECK(std::abs(fd - g[3 * k + a]) < 1e-7 * gscale * std::max(1.0, std::abs(field->value(point[0], point[1], point[2]))));

        const double gstep = 1e-6 * std::max(1.0, std::abs(point[a]));
        double gp[3], gm[3];
        plus[a] = point[a] + gstep;
        minus[a] = point[a] - gstep;
        const opd::PointBatch bp{&plus[0], &plus[1], &plus[2], 1}, bm{&minus[0], &minus[1], &minus[2], 1};
        field->gradients(bp, gp);
        field->gradients(bm, gm);
        for (int c = 0; c < 3; ++c) gradient_fd[a][c] = (gp[c] - gm[c]) / (plus[a] - minus[a]);
      }
      const int row[6] = {0, 1, 2, 0, 0, 1}, col[6] = {0, 1, 2, 1, 2, 2};
      for (int e = 0; e < 6; ++e) {
        CHECK(std::abs(gradient_fd[row[e]][col[e]] - h[6 * k + e]) < 1e-6 * hscale);
        CHECK(std::abs(gradient_fd[col[e]][row[e]] - h[6 * k + e]) < 1e-6 * hscale);
      }
    }
  }
}

TEST_CASE("built-ins: the ScalarField finite-difference defaults agree with the closed forms") {
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    const SamplePoints p = random_points(20, half_width(name), 13);
    std::vector<double> g(3 * p.size()), h(6 * p.size()), gfd(3 * p.size()), hfd(6 * p.size());
    field->gradients(p.batch3(), g.data());
    field->hessians(p.batch3(), h.data());
    field->opd::ScalarField::gradients(p.batch3(), gfd.data());
    field->opd::ScalarField::hessians(p.batch3(), hfd.data());
    for (int k = 0; k < p.size(); ++k) {
      const double fscale = std::max(1.0, std::abs(field->value(p.x[k], p.y[k], p.z[k])));
      double gscale = fscale, hscale = fscale;
      for (int a = 0; a < 3; ++a) gscale = std::max(gscale, std::abs(g[3 * k + a]));
      for (int a = 0; a < 6; ++a) hscale = std::max(hscale, std::abs(h[6 * k + a]));
      for (int a = 0; a < 3; ++a) CHECK(std::abs(gfd[3 * k + a] - g[3 * k + a]) < 1e-8 * gscale);
      for (int a = 0; a < 6; ++a) CHECK(std::abs(hfd[6 * k + a] - h[6 * k + a]) < 1e-5 * hscale);
    }
  }
}

TEST_CASE("built-ins on 2D batches: z = 0, z components of the derivatives zero") {
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    const SamplePoints p = random_points(10, 1.0, 14);
    // NaN-filled, so that an entry left unwritten fails.
    std::vector<double> v(p.size(), std::nan("")), g(3 * p.size(), std::nan("")), h(6 * p.size(), std::nan(""));
    field->values(p.batch2(), v.data());
    field->gradients(p.batch2(), g.data());
    field->hessians(p.batch2(), h.data());
    for (int k = 0; k < p.size(); ++k) {
      const Derivatives e = closed_forms().at(name)(p.x[k], p.y[k], 0.0);
      CHECK(relative_error(v[k], e.value, 1e-300) < 1e-13);
      CHECK(g[3 * k + 0] == doctest::Approx(e.g[0]).epsilon(1e-13));
      CHECK(g[3 * k + 1] == doctest::Approx(e.g[1]).epsilon(1e-13));
      CHECK(h[6 * k + 0] == doctest::Approx(e.h[0]).epsilon(1e-13));
      CHECK(h[6 * k + 1] == doctest::Approx(e.h[1]).epsilon(1e-13));
      CHECK(h[6 * k + 3] == doctest::Approx(e.h[3]).epsilon(1e-13));
      CHECK(g[3 * k + 2] == 0.0);
      CHECK(h[6 * k + 2] == 0.0);
      CHECK(h[6 * k + 4] == 0.0);
      CHECK(h[6 * k + 5] == 0.0);
    }
  }
}

TEST_CASE("built-ins: a batch's values are bit for bit those of its points one at a time") {
  // The batched loops run vectorized (and in wider copies on CPUs that have
  // AVX2 / AVX-512, target_clones.h); a point's value must not depend on its
  // lane or on where the batch ends. Odd sizes leave remainders after every
  // vector width.
  for (const std::string& name : opd::builtin_field_names()) {
    CAPTURE(name);
    const auto field = opd::make_builtin_field(name);
    for (int n : {1, 3, 7, 13, 37, 301}) {
      CAPTURE(n);
      const SamplePoints p = random_points(n, half_width(name), 17 + n);
      for (const bool flat : {false, true}) {
        std::vector<double> batch(n, std::nan("")), single(n, std::nan(""));
        field->values(flat ? p.batch2() : p.batch3(), batch.data());
        for (int k = 0; k < n; ++k) {
          const opd::PointBatch one{&p.x[k], &p.y[k], flat ? nullptr : &p.z[k], 1};
          field->values(one, &single[k]);
        }
        int differing = 0;
        for (int k = 0; k < n; ++k) differing += !(batch[k] == single[k]);
        CHECK(differing == 0);
      }
    }
  }
}

TEST_CASE("radial3 at and near the origin: value 0, gradient and Hessian 0, never NaN") {
  const auto field = opd::make_builtin_field("radial3");
  const double x[3] = {0.0, 1e-170, 1e-150}, y[3] = {0.0, 0.0, -2e-150}, z[3] = {0.0, 0.0, 0.0};
  const opd::PointBatch batch{x, y, z, 3};
  double v[3], g[9], h[18];
  field->values(batch, v);
  field->gradients(batch, g);
  field->hessians(batch, h);
  CHECK(v[0] == 0.0);
  for (int a = 0; a < 3; ++a) CHECK(g[a] == 0.0);
  for (int a = 0; a < 6; ++a) CHECK(h[a] == 0.0);
  for (double t : g) CHECK(std::isfinite(t));
  for (double t : h) CHECK(std::isfinite(t));
  // Away from the underflow region the unit gradient and the 1/r Hessian are back.
  CHECK(g[6] == doctest::Approx(1 / std::sqrt(5.0)).epsilon(1e-12));
  CHECK(h[6 * 2 + 0] == doctest::Approx(4 / (5 * std::sqrt(5.0)) * 1e150).epsilon(1e-12));
}

TEST_CASE("unknown built-in names throw naming them and listing the known ones") {
  try {
    opd::make_builtin_field("x3y3");
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    CHECK(message.find("\"x3y3\"") != std::string::npos);
    CHECK(message.find("x2y2") != std::string::npos);
    CHECK(message.find("paper_density3") != std::string::npos);
    CHECK(message.find("aniso:a,b,c") != std::string::npos);
  }
  CHECK_THROWS_AS(opd::builtin_formula("nope"), std::invalid_argument);
  CHECK_THROWS_AS(opd::make_builtin_field(""), std::invalid_argument);
  CHECK_THROWS_AS(opd::make_builtin_field("X2Y2"), std::invalid_argument);
}

TEST_CASE("aniso:a,b,c parses three finite numbers strictly") {
  try {
    opd::make_builtin_field("aniso:1,x,3");
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    CHECK(message.find("aniso:1,x,3") != std::string::npos);
    CHECK(message.find("\"x\"") != std::string::npos);
  }
  for (const char* bad : {"aniso:", "aniso:1,2", "aniso:1,2,3,4", "aniso:1,,3", "aniso:1,2,inf", "aniso:nan,1,1",
                          "aniso:1,2,3x", "aniso:1;2;3", "aniso:0x10,1,1", "aniso:1e999,1,1", "aniso:+1,2,3"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(opd::make_builtin_field(bad), std::invalid_argument);
    CHECK_THROWS_AS(opd::builtin_formula(bad), std::invalid_argument);
  }

  const auto field = opd::make_builtin_field("aniso:8,1,0.5");
  CHECK(field->has_analytic_derivatives());
  CHECK(field->value(1, 2, 3) == 8 + 4 + 4.5);
  CHECK(opd::builtin_formula("aniso:8,1,1") == "8*x^2+1*y^2+1*z^2");
  CHECK(opd::builtin_formula("aniso: 2.5 , -1e-3, 0") == "2.5*x^2+(-0.001)*y^2+0*z^2");
  const double x = 0.5, y = -2, z = 4;
  const opd::PointBatch one{&x, &y, &z, 1};
  double g[3], h[6];
  field->gradients(one, g);
  field->hessians(one, h);
  CHECK(g[0] == 8.0);
  CHECK(g[1] == -4.0);
  CHECK(g[2] == 4.0);
  CHECK(h[0] == 16.0);
  CHECK(h[1] == 2.0);
  CHECK(h[2] == 1.0);
  CHECK(h[3] == 0.0);

  CHECK(opd::make_anisotropic_quadratic(100, 1, 0)->description() == "100*x^2+1*y^2+0*z^2");
  CHECK_THROWS_AS(opd::make_anisotropic_quadratic(1, std::nan(""), 1), std::invalid_argument);
  CHECK_THROWS_AS(opd::make_anisotropic_quadratic(HUGE_VAL, 1, 1), std::invalid_argument);
}

#ifdef OPD_WITH_MUPARSER
TEST_CASE("FormulaField on builtin_formula(name) equals the built-in to 1e-13") {
  std::vector<std::string> names = opd::builtin_field_names();
  names.push_back("aniso:8,1,1");
  names.push_back("aniso:0.1,-3.25,0.3333333333333333");
  const SamplePoints p = random_points(500, 1.0, 15);
  for (const std::string& name : names) {
    CAPTURE(name);
    const auto builtin = opd::make_builtin_field(name);
    const opd::FormulaField formula(opd::builtin_formula(name));
    CHECK(formula.description() == builtin->description());
    for (const opd::PointBatch& batch : {p.batch3(), p.batch2()}) {
      std::vector<double> a(p.size()), b(p.size());
      builtin->values(batch, a.data());
      formula.values(batch, b.data());
      double worst = 0;
      for (int k = 0; k < p.size(); ++k) worst = std::max(worst, relative_error(a[k], b[k], 1e-300));
      CHECK(worst <= 1e-13);
    }
  }
}
#endif
