// BatchFormula: a recursive-descent compiler to a stack program, and the program
// run over chunks of points.
#include "batch_formula.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <locale>
#include <sstream>
#include <utility>

#include "batch_trig.h"
#include "opd/simd.h"

namespace opd {

// Named (within the anonymous namespace) so that a unity build's neighbours
// (builtin_fields.cpp, formula_field.cpp) keep their own kPi and helpers.
namespace {
namespace batch_program {

using Op = BatchFormula::Op;
using Instruction = BatchFormula::Instruction;

constexpr double kPi = 3.14159265358979323846;
constexpr double kE = 2.71828182845904523536;
// Deeper nesting is left to muparser: the compiler recurses once per level.
constexpr int kMaxNesting = 200;

struct NamedFunction {
  const char* name;
  Op op;
};
constexpr NamedFunction kUnaryFunctions[] = {
    {"sin", Op::kSin},     {"cos", Op::kCos},     {"tan", Op::kTan},     {"asin", Op::kAsin},
    {"acos", Op::kAcos},   {"atan", Op::kAtan},   {"sinh", Op::kSinh},   {"cosh", Op::kCosh},
    {"tanh", Op::kTanh},   {"asinh", Op::kAsinh}, {"acosh", Op::kAcosh}, {"atanh", Op::kAtanh},
    {"exp", Op::kExp},     {"log", Op::kLog},     {"ln", Op::kLog},      {"log10", Op::kLog10},
    {"log2", Op::kLog2},   {"sqrt", Op::kSqrt},   {"abs", Op::kAbs}};

// min and max as std::min / std::max of (running result, next argument), as
// muparser's loops take them.
double minimum(double a, double b) { return b < a ? b : a; }
double maximum(double a, double b) { return a < b ? b : a; }

double apply_unary(Op op, double a) {
  switch (op) {
    case Op::kNegate: return -a;
    case Op::kSquare: return a * a;
    case Op::kCube: return a * a * a;
    case Op::kFourth: return a * a * a * a;
    case Op::kSin: return std::sin(a);
    case Op::kCos: return std::cos(a);
    case Op::kTan: return std::tan(a);
    case Op::kAsin: return std::asin(a);
    case Op::kAcos: return std::acos(a);
    case Op::kAtan: return std::atan(a);
    case Op::kSinh: return std::sinh(a);
    case Op::kCosh: return std::cosh(a);
    case Op::kTanh: return std::tanh(a);
    case Op::kAsinh: return std::asinh(a);
    case Op::kAcosh: return std::acosh(a);
    case Op::kAtanh: return std::atanh(a);
    case Op::kExp: return std::exp(a);
    case Op::kLog: return std::log(a);
    case Op::kLog10: return std::log10(a);
    case Op::kLog2: return std::log2(a);
    case Op::kSqrt: return std::sqrt(a);
    case Op::kAbs: return std::abs(a);
    default: return a;
  }
}

double apply_binary(Op op, double a, double b) {
  switch (op) {
    case Op::kAdd: return a + b;
    case Op::kSubtract: return a - b;
    case Op::kMultiply: return a * b;
    case Op::kDivide: return a / b;
    case Op::kPower: return std::pow(a, b);
    case Op::kMin: return minimum(a, b);
    case Op::kMax: return maximum(a, b);
    default: return a;
  }
}

// The grammar, lowest precedence first:
//   sum     = product { ("+" | "-") product }
//   product = signed { ("*" | "/") signed }
//   signed  = ("-" | "+") signed | power
//   power   = primary [ "^" signed ]            (right-associative through signed)
//   primary = number | name | name "(" sum { "," sum } ")" | "(" sum ")"
class Compiler {
 public:
  explicit Compiler(const std::string& text) : text_(text) {}

  // The program, or false if the text is outside the subset.
  bool run(std::vector<Instruction>& program) {
    sum();
    skip_space();
    if (!ok_ || pos_ != text_.size() || depth_ != 1 || max_depth_ > BatchFormula::kMaxDepth) return false;
    program = std::move(program_);
    return true;
  }

 private:
  void sum() {
    if (!enter()) return;
    product();
    while (ok_) {
      if (accept('+')) {
        product();
        binary(Op::kAdd);
      } else if (accept('-')) {
        product();
        binary(Op::kSubtract);
      } else {
        break;
      }
    }
    --nesting_;
  }

  void product() {
    signed_term();
    while (ok_) {
      if (accept('*')) {
        signed_term();
        binary(Op::kMultiply);
      } else if (accept('/')) {
        signed_term();
        binary(Op::kDivide);
      } else {
        break;
      }
    }
  }

  void signed_term() {
    if (!enter()) return;
    if (accept('-')) {
      signed_term();
      unary(Op::kNegate);
    } else if (accept('+')) {
      signed_term();
    } else {
      power();
    }
    --nesting_;
  }

  void power() {
    primary();
    if (!ok_ || !accept('^')) return;
    signed_term();
    if (!ok_) return;
    // A literal exponent 2, 3 or 4 on a non-constant base: products (muparser's
    // for a variable base; std::pow otherwise, within an ulp or two).
    const std::size_t n = program_.size();
    if (n >= 2 && program_[n - 1].op == Op::kConstant && program_[n - 2].op != Op::kConstant) {
      const double p = program_[n - 1].constant;
      if (p == 2 || p == 3 || p == 4) {
        program_.pop_back();
        --depth_;
        return unary(p == 2 ? Op::kSquare : p == 3 ? Op::kCube : Op::kFourth);
      }
    }
    binary(Op::kPower, true);
  }

  void primary() {
    skip_space();
    if (pos_ >= text_.size()) return fail();
    const char c = text_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (accept('(')) {
      sum();
      if (!accept(')')) fail();
      return;
    }
    if (!std::isalpha(static_cast<unsigned char>(c)) && c != '_') return fail();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) ++pos_;
    const std::string name = text_.substr(start, pos_ - start);
    if (accept('(')) return call(name);
    if (name == "x") return emit(Op::kX);
    if (name == "y") return emit(Op::kY);
    if (name == "z") return emit(Op::kZ);
    if (name == "pi" || name == "_pi") return emit(Op::kConstant, kPi);
    if (name == "e" || name == "_e") return emit(Op::kConstant, kE);
    fail();
  }

  // After "name(": the arguments and ")".
  void call(const std::string& name) {
    int arguments = 0;
    const bool fold = name == "min" || name == "max";
    do {
      sum();
      ++arguments;
      // min and max fold from the left, as muparser's loops do.
      if (fold && arguments > 1) binary(name == "min" ? Op::kMin : Op::kMax);
    } while (ok_ && accept(','));
    if (!ok_ || !accept(')')) return fail();
    if (fold) return;
    if (name == "pow") {
      if (arguments != 2) return fail();
      return binary(Op::kPower, false);
    }
    if (arguments != 1) return fail();
    for (const NamedFunction& f : kUnaryFunctions)
      if (name == f.name) return unary(f.op);
    fail();
  }

  // Digits with an optional fraction and exponent, read in the classic locale.
  void number() {
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t from = pos_;
      while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) ++pos_;
      return pos_ - from;
    };
    std::size_t count = digits();
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      count += digits();
    }
    if (count == 0) return fail();
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      std::size_t p = pos_ + 1;
      if (p < text_.size() && (text_[p] == '+' || text_[p] == '-')) ++p;
      if (p < text_.size() && std::isdigit(static_cast<unsigned char>(text_[p]))) {
        pos_ = p;
        digits();
      }
    }
    std::istringstream in(text_.substr(start, pos_ - start));
    in.imbue(std::locale::classic());
    double value = 0;
    if (!(in >> value) || !std::isfinite(value)) return fail();
    emit(Op::kConstant, value);
  }

  // A unary operation; of a constant, folded (with glibc's functions, as
  // muparser folds or evaluates it).
  void unary(Op op) {
    if (!ok_) return;
    Instruction& last = program_.back();
    if (last.op == Op::kConstant) {
      last.constant = apply_unary(op, last.constant);
      return;
    }
    emit(op);
  }

  // A binary operation, folded where muparser's optimizer folds it: two
  // constants; sums and differences of constants and terms in one variable, and
  // their products and quotients by constants, into var * multiplier + constant;
  // var * var into var^2; var^0 and var^1 (`caret`: the ^ operator, not pow()).
  void binary(Op op, bool caret = false) {
    if (!ok_) return;
    const std::size_t n = program_.size();
    Term a, b;
    if (n >= 2 && as_term(program_[n - 2], a) && as_term(program_[n - 1], b)) {
      Term folded;
      bool square = false;
      if (fold(op, caret, a, b, folded, square)) {
        program_.pop_back();
        --depth_;
        program_.back() = square ? Instruction{variable_op(a.variable)} : instruction(folded);
        if (square) emit(Op::kSquare);
        return;
      }
    }
    emit(op);
  }

  // A push instruction as an operand of muparser's optimizer: a constant (kind
  // 0), a variable (1), or variable * m + c (2).
  struct Term {
    int kind = 0;
    int variable = 0;
    double m = 0, c = 0;
  };
  static bool as_term(const Instruction& in, Term& t) {
    switch (in.op) {
      case Op::kConstant: t = {0, 0, 0, in.constant}; return true;
      case Op::kX: case Op::kY: case Op::kZ: t = {1, static_cast<int>(in.op) - static_cast<int>(Op::kX), 1, 0}; return true;
      case Op::kAffineX: case Op::kAffineY: case Op::kAffineZ:
        t = {2, static_cast<int>(in.op) - static_cast<int>(Op::kAffineX), in.multiplier, in.constant};
        return true;
      default: return false;
    }
  }
  static Op variable_op(int variable) { return static_cast<Op>(static_cast<int>(Op::kX) + variable); }
  static Instruction instruction(const Term& t) {
    if (t.kind == 0) return {Op::kConstant, t.c};
    if (t.kind == 1) return {variable_op(t.variable)};
    return {static_cast<Op>(static_cast<int>(Op::kAffineX) + t.variable), t.c, t.m};
  }

  static bool fold(Op op, bool caret, const Term& a, const Term& b, Term& out, bool& square) {
    if (a.kind == 0 && b.kind == 0) {
      if (op == Op::kPower) out = {0, 0, 0, std::pow(a.c, b.c)};
      else out = {0, 0, 0, apply_binary(op, a.c, b.c)};
      return true;
    }
    const bool same_variable = a.kind != 0 && b.kind != 0 && a.variable == b.variable;
    switch (op) {
      case Op::kAdd:
      case Op::kSubtract: {
        if (!(a.kind == 0 || b.kind == 0 || same_variable)) return false;
        const double sign = op == Op::kSubtract ? -1 : 1;
        out = {2, a.kind != 0 ? a.variable : b.variable, a.m + sign * b.m, a.c + sign * b.c};
        return true;
      }
      case Op::kMultiply:
        if (a.kind == 1 && b.kind == 1 && same_variable) {
          square = true;
          return true;
        }
        if ((a.kind == 1 && b.kind == 0) || (a.kind == 0 && b.kind == 1)) {
          out = {2, a.kind == 1 ? a.variable : b.variable, a.c + b.c, 0};
          return true;
        }
        if (a.kind == 2 && b.kind == 0) {
          out = {2, a.variable, a.m * b.c, a.c * b.c};
          return true;
        }
        if (a.kind == 0 && b.kind == 2) {
          out = {2, b.variable, b.m * a.c, b.c * a.c};
          return true;
        }
        return false;
      case Op::kDivide:
        if (a.kind == 2 && b.kind == 0 && b.c != 0) {
          out = {2, a.variable, a.m / b.c, a.c / b.c};
          return true;
        }
        return false;
      case Op::kPower:
        if (caret && a.kind == 1 && b.kind == 0 && (b.c == 0 || b.c == 1)) {
          out = b.c == 0 ? Term{0, 0, 0, 1} : a;
          return true;
        }
        return false;
      default:
        return false;
    }
  }

  void emit(Op op, double constant = 0) {
    program_.push_back({op, constant});
    if (op <= Op::kConstant) {
      max_depth_ = std::max(max_depth_, ++depth_);
    } else if (op >= Op::kAdd) {
      --depth_;
    }
  }

  bool enter() {
    if (++nesting_ > kMaxNesting) fail();
    return ok_;
  }
  void fail() { ok_ = false; }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool accept(char c) {
    skip_space();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  const std::string& text_;
  std::size_t pos_ = 0;
  bool ok_ = true;
  int nesting_ = 0;
  int depth_ = 0;
  int max_depth_ = 0;
  std::vector<Instruction> program_;
};

constexpr int kChunk = 64;  // points per pass of the program

template <class F>
void apply(double* v, int n, F f) {
  OPD_SIMD()
  for (int i = 0; i < n; ++i) v[i] = f(v[i]);
}

// var * multiplier + constant, as muparser's cmVARMUL.
void affine(const double* var, const Instruction& in, double* v, int n) {
  const double m = in.multiplier, c = in.constant;
  OPD_SIMD()
  for (int i = 0; i < n; ++i) v[i] = var[i] * m + c;
}

template <class F>
void combine(double* a, const double* b, int n, F f) {
  OPD_SIMD()
  for (int i = 0; i < n; ++i) a[i] = f(a[i], b[i]);
}

// An operand of the derivative pass: value, gradient, Hessian (xx yy zz xy xz yz).
struct Jet {
  double v = 0;
  double g[3] = {0, 0, 0};
  double h[6] = {0, 0, 0, 0, 0, 0};
};

constexpr int kJetChunk = 16;  // points per pass of the derivative program

// u w^T + w u^T in the Hessian layout.
void add_symmetric_product(const double* u, const double* w, double scale, double* h) {
  h[0] += scale * 2 * u[0] * w[0];
  h[1] += scale * 2 * u[1] * w[1];
  h[2] += scale * 2 * u[2] * w[2];
  h[3] += scale * (u[0] * w[1] + u[1] * w[0]);
  h[4] += scale * (u[0] * w[2] + u[2] * w[0]);
  h[5] += scale * (u[1] * w[2] + u[2] * w[1]);
}

bool has_derivatives(const Jet& u) {
  for (double d : u.g)
    if (d != 0) return true;
  for (double d : u.h)
    if (d != 0) return true;
  return false;
}

// u <- f(u) from f(a), f'(a), f''(a): g = f' g, H = f' H + f'' g g^T. A
// constant operand stays one (no 0 * inf where f' is infinite).
void chain(Jet& u, double f0, double f1, double f2) {
  if (has_derivatives(u)) {
    for (double& d : u.h) d *= f1;
    add_symmetric_product(u.g, u.g, 0.5 * f2, u.h);
    for (double& d : u.g) d *= f1;
  }
  u.v = f0;
}

// f'(a) and f''(a) of a unary operation (its value: apply_unary).
void unary_slopes(Op op, double a, double& f1, double& f2) {
  constexpr double kLn10 = 2.30258509299404568402, kLn2 = 0.693147180559945309417;
  switch (op) {
    case Op::kNegate: f1 = -1, f2 = 0; return;
    case Op::kSquare: f1 = 2 * a, f2 = 2; return;
    case Op::kCube: f1 = 3 * a * a, f2 = 6 * a; return;
    case Op::kFourth: f1 = 4 * a * a * a, f2 = 12 * a * a; return;
    case Op::kSin: f1 = std::cos(a), f2 = -std::sin(a); return;
    case Op::kCos: f1 = -std::sin(a), f2 = -std::cos(a); return;
    case Op::kTan: {
      const double t = std::tan(a);
      f1 = 1 + t * t, f2 = 2 * t * (1 + t * t);
      return;
    }
    case Op::kAsin:
    case Op::kAcos: {
      const double r = 1 / std::sqrt(1 - a * a), sign = op == Op::kAsin ? 1 : -1;
      f1 = sign * r, f2 = sign * a * r * r * r;
      return;
    }
    case Op::kAtan: {
      const double r = 1 / (1 + a * a);
      f1 = r, f2 = -2 * a * r * r;
      return;
    }
    case Op::kSinh: f1 = std::cosh(a), f2 = std::sinh(a); return;
    case Op::kCosh: f1 = std::sinh(a), f2 = std::cosh(a); return;
    case Op::kTanh: {
      const double t = std::tanh(a);
      f1 = 1 - t * t, f2 = -2 * t * (1 - t * t);
      return;
    }
    case Op::kAsinh:
    case Op::kAcosh: {
      const double r = 1 / std::sqrt(op == Op::kAsinh ? a * a + 1 : a * a - 1);
      f1 = r, f2 = -a * r * r * r;
      return;
    }
    case Op::kAtanh: {
      const double r = 1 / (1 - a * a);
      f1 = r, f2 = 2 * a * r * r;
      return;
    }
    case Op::kExp: f1 = f2 = std::exp(a); return;
    case Op::kLog: f1 = 1 / a, f2 = -1 / (a * a); return;
    case Op::kLog10: f1 = 1 / (a * kLn10), f2 = -1 / (a * a * kLn10); return;
    case Op::kLog2: f1 = 1 / (a * kLn2), f2 = -1 / (a * a * kLn2); return;
    case Op::kSqrt: {
      const double r = std::sqrt(a);
      f1 = 0.5 / r, f2 = -0.25 / (r * r * r);
      return;
    }
    case Op::kAbs: f1 = a > 0 ? 1 : a < 0 ? -1 : 0, f2 = 0; return;
    default: f1 = f2 = 0; return;
  }
}

// a <- a op b.
void combine_jets(Op op, Jet& a, const Jet& b) {
  switch (op) {
    case Op::kAdd:
    case Op::kSubtract: {
      const double sign = op == Op::kAdd ? 1 : -1;
      for (int k = 0; k < 3; ++k) a.g[k] += sign * b.g[k];
      for (int k = 0; k < 6; ++k) a.h[k] += sign * b.h[k];
      a.v = op == Op::kAdd ? a.v + b.v : a.v - b.v;
      return;
    }
    case Op::kMultiply: {
      for (int k = 0; k < 6; ++k) a.h[k] = a.v * b.h[k] + b.v * a.h[k];
      add_symmetric_product(a.g, b.g, 1, a.h);
      for (int k = 0; k < 3; ++k) a.g[k] = a.v * b.g[k] + b.v * a.g[k];
      a.v *= b.v;
      return;
    }
    case Op::kDivide: {  // q = a / b: q' = (a' - q b') / b, q'' = (a'' - q b'' - sym(q', b')) / b
      const double q = a.v / b.v;
      for (int k = 0; k < 3; ++k) a.g[k] = (a.g[k] - q * b.g[k]) / b.v;
      for (int k = 0; k < 6; ++k) a.h[k] -= q * b.h[k];
      add_symmetric_product(a.g, b.g, -1, a.h);
      for (double& d : a.h) d /= b.v;
      a.v = q;
      return;
    }
    case Op::kPower: {
      const double value = std::pow(a.v, b.v);
      if (!has_derivatives(b)) {  // a^c
        const double c = b.v;
        chain(a, value, c * std::pow(a.v, c - 1), c * (c - 1) * std::pow(a.v, c - 2));
        return;
      }
      if (!has_derivatives(a)) {  // k^b
        const double ln = std::log(a.v);
        Jet e = b;
        chain(e, value, value * ln, value * ln * ln);
        a = e;
        return;
      }
      // a^b = exp(w), w = b ln a: w' = b a'/a + ln a b', w'' = b (a''/a - a'a'^T/a^2) + sym(b', a')/a + ln a b''.
      const double ln = std::log(a.v);
      Jet w;
      for (int k = 0; k < 3; ++k) w.g[k] = b.v * a.g[k] / a.v + ln * b.g[k];
      for (int k = 0; k < 6; ++k) w.h[k] = b.v * a.h[k] / a.v + ln * b.h[k];
      add_symmetric_product(a.g, a.g, -0.5 * b.v / (a.v * a.v), w.h);
      add_symmetric_product(b.g, a.g, 1 / a.v, w.h);
      for (int k = 0; k < 6; ++k) a.h[k] = value * w.h[k];
      add_symmetric_product(w.g, w.g, 0.5 * value, a.h);
      for (int k = 0; k < 3; ++k) a.g[k] = value * w.g[k];
      a.v = value;
      return;
    }
    case Op::kMin:
      if (b.v < a.v) a = b;
      return;
    case Op::kMax:
      if (a.v < b.v) a = b;
      return;
    default: return;
  }
}

}  // namespace batch_program
}  // namespace

std::unique_ptr<BatchFormula> BatchFormula::compile(const std::string& formula) {
  using namespace batch_program;
  std::vector<Instruction> program;
  if (!Compiler(formula).run(program)) return nullptr;
  std::unique_ptr<BatchFormula> compiled(new BatchFormula());
  compiled->program_ = std::move(program);
  return compiled;
}

void BatchFormula::values(const PointBatch& batch, double* out) const {
  using namespace batch_program;
  alignas(64) double storage[kMaxDepth + 1][kChunk];
  // The stack's slots; an out-of-place operation writes the slot above the top
  // and swaps the two pointers.
  double* slot[kMaxDepth + 1];
  for (int i = 0; i <= kMaxDepth; ++i) slot[i] = storage[i];
  for (int start = 0; start < batch.size; start += kChunk) {
    const int n = std::min(kChunk, batch.size - start);
    int top = -1;
    for (const Instruction& instruction : program_) {
      double* v = instruction.op >= Op::kAdd ? slot[--top] : instruction.op <= Op::kConstant ? slot[++top] : slot[top];
      const double* w = slot[top + 1];  // a binary operation's second operand
      switch (instruction.op) {
        case Op::kX: std::copy(batch.x + start, batch.x + start + n, v); break;
        case Op::kY: std::copy(batch.y + start, batch.y + start + n, v); break;
        case Op::kZ:
          if (batch.z != nullptr) {
            std::copy(batch.z + start, batch.z + start + n, v);
          } else {
            std::fill(v, v + n, 0.0);
          }
          break;
        case Op::kAffineX: affine(batch.x + start, instruction, v, n); break;
        case Op::kAffineY: affine(batch.y + start, instruction, v, n); break;
        case Op::kAffineZ:
          if (batch.z != nullptr) {
            affine(batch.z + start, instruction, v, n);
          } else {
            std::fill(v, v + n, 0 * instruction.multiplier + instruction.constant);
          }
          break;
        case Op::kConstant: std::fill(v, v + n, instruction.constant); break;
        case Op::kNegate: apply(v, n, [](double a) { return -a; }); break;
        case Op::kSquare: apply(v, n, [](double a) { return a * a; }); break;
        case Op::kCube: apply(v, n, [](double a) { return a * a * a; }); break;
        case Op::kFourth: apply(v, n, [](double a) { return a * a * a * a; }); break;
        case Op::kSin:
        case Op::kCos:
          if (instruction.op == Op::kSin) {
            sin_batch(v, slot[top + 1], n);
          } else {
            cos_batch(v, slot[top + 1], n);
          }
          std::swap(slot[top], slot[top + 1]);
          break;
        case Op::kTan: apply(v, n, [](double a) { return std::tan(a); }); break;
        case Op::kAsin: apply(v, n, [](double a) { return std::asin(a); }); break;
        case Op::kAcos: apply(v, n, [](double a) { return std::acos(a); }); break;
        case Op::kAtan: apply(v, n, [](double a) { return std::atan(a); }); break;
        case Op::kSinh: apply(v, n, [](double a) { return std::sinh(a); }); break;
        case Op::kCosh: apply(v, n, [](double a) { return std::cosh(a); }); break;
        case Op::kTanh: apply(v, n, [](double a) { return std::tanh(a); }); break;
        case Op::kAsinh: apply(v, n, [](double a) { return std::asinh(a); }); break;
        case Op::kAcosh: apply(v, n, [](double a) { return std::acosh(a); }); break;
        case Op::kAtanh: apply(v, n, [](double a) { return std::atanh(a); }); break;
        case Op::kExp: apply(v, n, [](double a) { return std::exp(a); }); break;
        case Op::kLog: apply(v, n, [](double a) { return std::log(a); }); break;
        case Op::kLog10: apply(v, n, [](double a) { return std::log10(a); }); break;
        case Op::kLog2: apply(v, n, [](double a) { return std::log2(a); }); break;
        case Op::kSqrt: apply(v, n, [](double a) { return std::sqrt(a); }); break;
        case Op::kAbs: apply(v, n, [](double a) { return std::abs(a); }); break;
        case Op::kAdd: combine(v, w, n, [](double a, double b) { return a + b; }); break;
        case Op::kSubtract: combine(v, w, n, [](double a, double b) { return a - b; }); break;
        case Op::kMultiply: combine(v, w, n, [](double a, double b) { return a * b; }); break;
        case Op::kDivide: combine(v, w, n, [](double a, double b) { return a / b; }); break;
        case Op::kPower: combine(v, w, n, [](double a, double b) { return std::pow(a, b); }); break;
        case Op::kMin: combine(v, w, n, minimum); break;
        case Op::kMax: combine(v, w, n, maximum); break;
      }
    }
    std::copy(slot[0], slot[0] + n, out + start);
  }
}

void BatchFormula::derivatives(const PointBatch& batch, double* gradient, double* hessian) const {
  using namespace batch_program;
  Jet stack[kMaxDepth][kJetChunk];
  for (int start = 0; start < batch.size; start += kJetChunk) {
    const int n = std::min(kJetChunk, batch.size - start);
    int top = -1;
    for (const Instruction& instruction : program_) {
      const Op op = instruction.op;
      if (op <= Op::kConstant) {
        Jet* v = stack[++top];
        const int axis = op == Op::kConstant ? -1 : (static_cast<int>(op) - static_cast<int>(Op::kX)) % 3;
        const bool affine = op >= Op::kAffineX && op <= Op::kAffineZ;
        const double* coordinate = axis == 0 ? batch.x : axis == 1 ? batch.y : axis == 2 ? batch.z : nullptr;
        for (int i = 0; i < n; ++i) {
          v[i] = Jet();
          if (axis < 0) {
            v[i].v = instruction.constant;
            continue;
          }
          const double t = coordinate != nullptr ? coordinate[start + i] : 0;
          v[i].v = affine ? t * instruction.multiplier + instruction.constant : t;
          v[i].g[axis] = affine ? instruction.multiplier : 1;
        }
      } else if (op >= Op::kAdd) {
        --top;
        for (int i = 0; i < n; ++i) combine_jets(op, stack[top][i], stack[top + 1][i]);
      } else {
        for (int i = 0; i < n; ++i) {
          Jet& u = stack[top][i];
          double f1 = 0, f2 = 0;
          unary_slopes(op, u.v, f1, f2);
          chain(u, apply_unary(op, u.v), f1, f2);
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      Jet& r = stack[0][i];
      if (batch.z == nullptr) r.g[2] = r.h[2] = r.h[4] = r.h[5] = 0;  // the 2D convention
      if (gradient != nullptr)
        for (int k = 0; k < 3; ++k) gradient[3 * (start + i) + k] = r.g[k];
      if (hessian != nullptr)
        for (int k = 0; k < 6; ++k) hessian[6 * (start + i) + k] = r.h[k];
    }
  }
}

}  // namespace opd
