// BatchFormula::compile: a recursive-descent compiler from muparser's
// arithmetic subset to a stack program (opd/batch_formula.h).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <locale>
#include <sstream>
#include <utility>

#include "batch_formula_ops.h"
#include "opd/batch_formula.h"
#include "opd/math_constants.h"

namespace opd {

namespace batch_program {
namespace {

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

}  // namespace
}  // namespace batch_program

std::unique_ptr<BatchFormula> BatchFormula::compile(const std::string& formula) {
  using namespace batch_program;
  std::vector<Instruction> program;
  if (!Compiler(formula).run(program)) return nullptr;
  std::unique_ptr<BatchFormula> compiled(new BatchFormula());
  compiled->program_ = std::move(program);
  return compiled;
}

}  // namespace opd
