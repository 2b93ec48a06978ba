#include "opd/builtin_fields.h"
#include "opd/math_constants.h"

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>

#include "opd/batch_trig.h"
#include "opd/target_clones.h"

namespace opd {

namespace {


// A formula is a small struct with
//   double value(double x, double y, double z) const;
//   void gradient(double x, double y, double z, double* g) const;  // g[0..2]
//   void hessian(double x, double y, double z, double* h) const;   // h[0..5]: xx yy zz xy xz yz
// plus kName / kFormula for the fixed ones. Every value() follows the operation order of
// the bytecode muparser 2.3.3 makes from kFormula (x^2 -> x*x, x^4 -> ((x*x)*x)*x,
// c*x^2 -> c*(x*x), pi*(x+0.5) -> pi*x + pi*0.5 after its constant folding), so that
// FormulaField(kFormula) agrees with the compiled field to the last bit, or within an
// ulp where muparser calls pow(t, 2).

struct SumOfSquares {
  static constexpr const char* kName = "x2y2";
  static constexpr const char* kFormula = "x^2+y^2";
  double value(double x, double y, double) const { return x * x + y * y; }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 2 * x;
    g[1] = 2 * y;
    g[2] = 0;
  }
  void hessian(double, double, double, double* h) const {
    h[0] = 2;
    h[1] = 2;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

struct SumOfFourthPowers {
  static constexpr const char* kName = "x4y4";
  static constexpr const char* kFormula = "x^4+y^4";
  double value(double x, double y, double) const { return x * x * x * x + y * y * y * y; }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 4 * x * x * x;
    g[1] = 4 * y * y * y;
    g[2] = 0;
  }
  void hessian(double x, double y, double, double* h) const {
    h[0] = 12 * x * x;
    h[1] = 12 * y * y;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

struct Saddle {
  static constexpr const char* kName = "xy";
  static constexpr const char* kFormula = "x*y";
  double value(double x, double y, double) const { return x * y; }
  void gradient(double x, double y, double, double* g) const {
    g[0] = y;
    g[1] = x;
    g[2] = 0;
  }
  void hessian(double, double, double, double* h) const {
    h[0] = h[1] = h[2] = 0;
    h[3] = 1;
    h[4] = h[5] = 0;
  }
};

struct Anisotropic100 {
  static constexpr const char* kName = "aniso100";
  static constexpr const char* kFormula = "100*x^2+y^2";
  double value(double x, double y, double) const { return 100 * (x * x) + y * y; }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 200 * x;
    g[1] = 2 * y;
    g[2] = 0;
  }
  void hessian(double, double, double, double* h) const {
    h[0] = 200;
    h[1] = 2;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

struct QuarticShift {
  static constexpr const char* kName = "quartic_shift";
  static constexpr const char* kFormula = "x^4+y^4+(x-3)^2+(y-3)^2";
  double value(double x, double y, double) const {
    const double dx = x - 3;
    const double dy = y - 3;
    return x * x * x * x + y * y * y * y + dx * dx + dy * dy;
  }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 4 * x * x * x + 2 * (x - 3);
    g[1] = 4 * y * y * y + 2 * (y - 3);
    g[2] = 0;
  }
  void hessian(double x, double y, double, double* h) const {
    h[0] = 12 * x * x + 2;
    h[1] = 12 * y * y + 2;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

// SinCos::values: element by element, so the AVX2 copy gives the same bits
// (target_clones.h).
OPD_TARGET_CLONES void sincos_values(const double* x, const double* y, int n, double* out) {
  constexpr int kBlock = 128;
  double phase[kBlock], sine[kBlock];
  for (int begin = 0; begin < n; begin += kBlock) {
    const int count = std::min(kBlock, n - begin);
    for (int k = 0; k < count; ++k) phase[k] = kPi * x[begin + k] + kPi * 0.5;
    sin_batch(phase, sine, count);
    for (int k = 0; k < count; ++k) phase[k] = kPi * y[begin + k];
    cos_batch(phase, out + begin, count);
    for (int k = 0; k < count; ++k) out[begin + k] *= sine[k];
  }
}

struct SinCos {
  static constexpr const char* kName = "sincos";
  static constexpr const char* kFormula = "sin(pi*(x+0.5))*cos(pi*y)";
  // muparser folds pi*(x+0.5) into pi*x + pi*0.5; do the same.
  static double phase_x(double x) { return kPi * x + kPi * 0.5; }
  double value(double x, double y, double) const {
    return std::sin(phase_x(x)) * std::cos(kPi * y);
  }
  // The same within a few ulp, a block of points at a time (see batch_trig.h).
  void values(const PointBatch& batch, double* out) const { sincos_values(batch.x, batch.y, batch.size, out); }
  void gradient(double x, double y, double, double* g) const {
    const double a = phase_x(x);
    const double b = kPi * y;
    g[0] = kPi * std::cos(a) * std::cos(b);
    g[1] = -kPi * std::sin(a) * std::sin(b);
    g[2] = 0;
  }
  void hessian(double x, double y, double, double* h) const {
    const double a = phase_x(x);
    const double b = kPi * y;
    const double pi2 = kPi * kPi;
    const double diagonal = -pi2 * std::sin(a) * std::cos(b);
    h[0] = diagonal;
    h[1] = diagonal;
    h[2] = 0;
    h[3] = -pi2 * std::cos(a) * std::sin(b);
    h[4] = h[5] = 0;
  }
};

struct Cubic2 {
  static constexpr const char* kName = "cubic2";
  static constexpr const char* kFormula = "x^3+y^3";
  double value(double x, double y, double) const { return x * x * x + y * y * y; }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 3 * x * x;
    g[1] = 3 * y * y;
    g[2] = 0;
  }
  void hessian(double x, double y, double, double* h) const {
    h[0] = 6 * x;
    h[1] = 6 * y;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

struct Fig14 {
  static constexpr const char* kName = "fig14";
  static constexpr const char* kFormula = "x^2+1e-5*y^2+y^4";
  double value(double x, double y, double) const {
    return x * x + 1e-5 * (y * y) + y * y * y * y;
  }
  void gradient(double x, double y, double, double* g) const {
    g[0] = 2 * x;
    g[1] = 2e-5 * y + 4 * y * y * y;
    g[2] = 0;
  }
  void hessian(double, double y, double, double* h) const {
    h[0] = 2;
    h[1] = 2e-5 + 12 * y * y;
    h[2] = h[3] = h[4] = h[5] = 0;
  }
};

struct Radial3 {
  static constexpr const char* kName = "radial3";
  static constexpr const char* kFormula = "sqrt(x^2+y^2+z^2)";
  double value(double x, double y, double z) const { return std::sqrt(x * x + y * y + z * z); }
  // At the origin (r2 == 0) gradient and Hessian are 0: see builtin_fields.h.
  void gradient(double x, double y, double z, double* g) const {
    const double r = value(x, y, z);
    if (r == 0) {
      g[0] = g[1] = g[2] = 0;
      return;
    }
    g[0] = x / r;
    g[1] = y / r;
    g[2] = z / r;
  }
  // (I - n n^T) / r written as (r^2 I - p p^T) / r^3, divided by r three times so that
  // neither r^3 nor the numerators underflow into 0/0 for tiny r.
  void hessian(double x, double y, double z, double* h) const {
    const double r = value(x, y, z);
    if (r == 0) {
      h[0] = h[1] = h[2] = h[3] = h[4] = h[5] = 0;
      return;
    }
    const auto over_r3 = [r](double t) { return t / r / r / r; };
    h[0] = over_r3(y * y + z * z);
    h[1] = over_r3(x * x + z * z);
    h[2] = over_r3(x * x + y * y);
    h[3] = over_r3(-(x * y));
    h[4] = over_r3(-(x * z));
    h[5] = over_r3(-(y * z));
  }
};

struct Cubic3 {
  static constexpr const char* kName = "cubic3";
  static constexpr const char* kFormula = "x^3+y^3+z^3";
  double value(double x, double y, double z) const { return x * x * x + y * y * y + z * z * z; }
  void gradient(double x, double y, double z, double* g) const {
    g[0] = 3 * x * x;
    g[1] = 3 * y * y;
    g[2] = 3 * z * z;
  }
  void hessian(double x, double y, double z, double* h) const {
    h[0] = 6 * x;
    h[1] = 6 * y;
    h[2] = 6 * z;
    h[3] = h[4] = h[5] = 0;
  }
};

// rho = 1 / D with D = s^2 + 0.001 and s = |p|^2 over the first kDim coordinates:
// grad rho = -4 s p / D^2,
// Hess rho = -4 (s I + 2 p p^T) / D^2 + 32 s^2 p p^T / D^3.
template <int kDim>
struct RadialDensity {
  static constexpr double kOffset = 0.001;
  static double squared_norm(double x, double y, double z) {
    return kDim == 3 ? x * x + y * y + z * z : x * x + y * y;
  }
  double value(double x, double y, double z) const {
    const double s = squared_norm(x, y, z);
    return 1 / (s * s + kOffset);
  }
  void gradient(double x, double y, double z, double* g) const {
    const double s = squared_norm(x, y, z);
    const double inverse = 1 / (s * s + kOffset);
    const double factor = -4 * s * inverse * inverse;
    g[0] = factor * x;
    g[1] = factor * y;
    g[2] = kDim == 3 ? factor * z : 0.0;
  }
  void hessian(double x, double y, double z, double* h) const {
    const double s = squared_norm(x, y, z);
    const double inverse = 1 / (s * s + kOffset);
    const double inverse2 = inverse * inverse;
    const double diagonal = -4 * s * inverse2;
    const double outer = -8 * inverse2 + 32 * s * s * inverse2 * inverse;  // times p_i p_j
    const double p[3] = {x, y, kDim == 3 ? z : 0.0};
    h[0] = diagonal + outer * p[0] * p[0];
    h[1] = diagonal + outer * p[1] * p[1];
    h[2] = kDim == 3 ? diagonal + outer * p[2] * p[2] : 0.0;
    h[3] = outer * p[0] * p[1];
    h[4] = outer * p[0] * p[2];
    h[5] = outer * p[1] * p[2];
  }
};

struct PaperDensity : RadialDensity<2> {
  static constexpr const char* kName = "paper_density";
  static constexpr const char* kFormula = "1/((x^2+y^2)^2+0.001)";
};

struct PaperDensity3 : RadialDensity<3> {
  static constexpr const char* kName = "paper_density3";
  static constexpr const char* kFormula = "1/((x^2+y^2+z^2)^2+0.001)";
};

struct Fig15 {
  static constexpr const char* kName = "fig15";
  static constexpr const char* kFormula = "x^2+y^2+0.01*z^2";
  double value(double x, double y, double z) const { return x * x + y * y + 0.01 * (z * z); }
  void gradient(double x, double y, double z, double* g) const {
    g[0] = 2 * x;
    g[1] = 2 * y;
    g[2] = 0.02 * z;
  }
  void hessian(double, double, double, double* h) const {
    h[0] = 2;
    h[1] = 2;
    h[2] = 0.02;
    h[3] = h[4] = h[5] = 0;
  }
};

struct AnisotropicQuadratic {
  double a, b, c;
  double value(double x, double y, double z) const { return a * (x * x) + b * (y * y) + c * (z * z); }
  void gradient(double x, double y, double z, double* g) const {
    g[0] = 2 * a * x;
    g[1] = 2 * b * y;
    g[2] = 2 * c * z;
  }
  void hessian(double, double, double, double* h) const {
    h[0] = 2 * a;
    h[1] = 2 * b;
    h[2] = 2 * c;
    h[3] = h[4] = h[5] = 0;
  }
};

// Whether a formula evaluates whole batches itself (values(batch, out)).
template <class Formula, class = void>
struct EvaluatesBatches : std::false_type {};
template <class Formula>
struct EvaluatesBatches<Formula, std::void_t<decltype(std::declval<const Formula&>().values(
                                     std::declval<const PointBatch&>(), static_cast<double*>(nullptr)))>>
    : std::true_type {};

// Calls body(k, x, y, z) for every point, with z = 0 on 2D batches. The branch on z is
// taken once per batch, so each loop body is a straight inlined formula; k is a
// std::ptrdiff_t so that the output offsets 3k and 6k cannot overflow an int.
template <class Body>
void for_each_point(const PointBatch& batch, Body&& body) {
  const double* x = batch.x;
  const double* y = batch.y;
  const double* z = batch.z;
  if (z != nullptr) {
    for (std::ptrdiff_t k = 0; k < batch.size; ++k) body(k, x[k], y[k], z[k]);
  } else {
    for (std::ptrdiff_t k = 0; k < batch.size; ++k) body(k, x[k], y[k], 0.0);
  }
}

// out[k] = formula.value at every point (z = 0 on 2D batches): element by
// element, so the AVX copies give the same bits (target_clones.h).
template <class Formula>
OPD_TARGET_CLONES void formula_values(const Formula& formula, const double* x, const double* y, const double* z,
                                      std::ptrdiff_t n, double* out) {
  if (z != nullptr) {
    for (std::ptrdiff_t k = 0; k < n; ++k) out[k] = formula.value(x[k], y[k], z[k]);
  } else {
    for (std::ptrdiff_t k = 0; k < n; ++k) out[k] = formula.value(x[k], y[k], 0.0);
  }
}

// A formula struct as a ScalarField. The formula object is immutable after
// construction, so concurrent calls are safe.
template <class Formula>
class CompiledField final : public ScalarField {
 public:
  CompiledField(Formula formula, std::string description)
      : formula_(std::move(formula)), description_(std::move(description)) {}

  void values(const PointBatch& batch, double* out) const override {
    if constexpr (EvaluatesBatches<Formula>::value) {
      formula_.values(batch, out);
    } else {
      formula_values(formula_, batch.x, batch.y, batch.z, batch.size, out);
    }
  }

  void gradients(const PointBatch& batch, double* out) const override {
    for_each_point(batch, [&](std::ptrdiff_t k, double x, double y, double z) {
      formula_.gradient(x, y, z, out + 3 * k);
    });
    if (batch.z == nullptr) {  // 2D convention of scalar_field.h
      for (std::ptrdiff_t k = 0; k < batch.size; ++k) out[3 * k + 2] = 0;
    }
  }

  void hessians(const PointBatch& batch, double* out) const override {
    for_each_point(batch, [&](std::ptrdiff_t k, double x, double y, double z) {
      formula_.hessian(x, y, z, out + 6 * k);
    });
    if (batch.z == nullptr) {
      for (std::ptrdiff_t k = 0; k < batch.size; ++k) {
        out[6 * k + 2] = 0;
        out[6 * k + 4] = 0;
        out[6 * k + 5] = 0;
      }
    }
  }

  bool has_analytic_derivatives() const override { return true; }
  std::string description() const override { return description_; }

 private:
  Formula formula_;
  std::string description_;
};

struct BuiltinEntry {
  const char* name;
  const char* formula;
  std::unique_ptr<ScalarField> (*make)();
};

template <class Formula>
std::unique_ptr<ScalarField> make_fixed() {
  return std::make_unique<CompiledField<Formula>>(Formula{}, Formula::kFormula);
}

template <class Formula>
constexpr BuiltinEntry entry() {
  return {Formula::kName, Formula::kFormula, &make_fixed<Formula>};
}

constexpr BuiltinEntry kBuiltins[] = {
    entry<SumOfSquares>(), entry<SumOfFourthPowers>(), entry<Saddle>(),
    entry<Anisotropic100>(), entry<QuarticShift>(), entry<SinCos>(),
    entry<Cubic2>(), entry<Fig14>(), entry<Radial3>(),
    entry<Cubic3>(), entry<Fig15>(), entry<PaperDensity>(),
    entry<PaperDensity3>(),
};

constexpr const char* kAnisoPrefix = "aniso:";

std::string known_names() {
  std::string list;
  for (const BuiltinEntry& builtin : kBuiltins) {
    list += builtin.name;
    list += ", ";
  }
  return list + "aniso:a,b,c";
}

[[noreturn]] void throw_bad_aniso(const std::string& name, const std::string& why) {
  throw std::invalid_argument("built-in field \"" + name + "\": " + why +
                              "; expected aniso:a,b,c with three finite numbers, e.g. aniso:8,1,1");
}

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

// Parses the "a,b,c" of "aniso:a,b,c": exactly three comma-separated finite numbers
// (blanks around each allowed, nothing else). std::from_chars is locale-independent.
AnisotropicQuadratic parse_aniso(const std::string& name) {
  const std::string list = name.substr(std::char_traits<char>::length(kAnisoPrefix));
  double coefficient[3] = {0, 0, 0};
  std::size_t begin = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = list.find(',', begin);
    if ((i < 2) != (comma != std::string::npos)) {
      throw_bad_aniso(name, "wrong number of coefficients");
    }
    const std::string field = trim(list.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    const char* first = field.data();
    const char* last = field.data() + field.size();
    const auto [end, error] = std::from_chars(first, last, coefficient[i]);
    if (field.empty() || error != std::errc() || end != last || !std::isfinite(coefficient[i])) {
      throw_bad_aniso(name, "coefficient " + std::to_string(i + 1) + " (\"" + field + "\") is not a finite number");
    }
    begin = comma + 1;
  }
  return {coefficient[0], coefficient[1], coefficient[2]};
}

// Shortest text that reads back to exactly v (std::to_chars, locale-independent), in
// parentheses when negative so that "a*x^2+b*y^2" stays a valid formula.
std::string format_coefficient(double v) {
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, v);
  (void)error;  // 64 characters always suffice for a double
  const std::string text(buffer, end);
  return std::signbit(v) ? "(" + text + ")" : text;
}

std::string anisotropic_formula(const AnisotropicQuadratic& q) {
  return format_coefficient(q.a) + "*x^2+" + format_coefficient(q.b) + "*y^2+" +
         format_coefficient(q.c) + "*z^2";
}

bool starts_with_aniso(const std::string& name) { return name.rfind(kAnisoPrefix, 0) == 0; }

const BuiltinEntry* find_fixed(const std::string& name) {
  for (const BuiltinEntry& builtin : kBuiltins) {
    if (name == builtin.name) return &builtin;
  }
  return nullptr;
}

[[noreturn]] void throw_unknown(const std::string& name) {
  throw std::invalid_argument("unknown built-in field \"" + name + "\"; known: " + known_names());
}

}  // namespace

std::unique_ptr<ScalarField> make_anisotropic_quadratic(double a, double b, double c) {
  if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c)) {
    throw std::invalid_argument("make_anisotropic_quadratic: coefficients must be finite, got " +
                                std::to_string(a) + ", " + std::to_string(b) + ", " + std::to_string(c));
  }
  const AnisotropicQuadratic q{a, b, c};
  return std::make_unique<CompiledField<AnisotropicQuadratic>>(q, anisotropic_formula(q));
}

std::unique_ptr<ScalarField> make_builtin_field(const std::string& name) {
  if (const BuiltinEntry* builtin = find_fixed(name)) return builtin->make();
  if (starts_with_aniso(name)) {
    const AnisotropicQuadratic q = parse_aniso(name);
    return make_anisotropic_quadratic(q.a, q.b, q.c);
  }
  throw_unknown(name);
}

std::vector<std::string> builtin_field_names() {
  std::vector<std::string> names;
  for (const BuiltinEntry& builtin : kBuiltins) names.emplace_back(builtin.name);
  return names;
}

std::string builtin_formula(const std::string& name) {
  if (const BuiltinEntry* builtin = find_fixed(name)) return builtin->formula;
  if (starts_with_aniso(name)) return anisotropic_formula(parse_aniso(name));
  throw_unknown(name);
}

}  // namespace opd
