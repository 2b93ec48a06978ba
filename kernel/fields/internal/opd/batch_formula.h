// A formula compiled for whole batches of points: each operation runs over a chunk
// of points at once, in loops the compiler vectorizes, with sin and cos from
// batch_trig.h.
//
// muparser evaluates one point per call of its bytecode (formula_field.cpp says
// why not its bulk mode): on Fig. 8 as a formula, sin(pi*(x+0.5))*cos(pi*y), glibc's
// scalar sin and cos and muparser's interpreter were 49% of the run. This compiler
// knows muparser's arithmetic subset: numbers, x y z, pi e _pi _e, + - * / ^
// (right-associative, binding tighter than a unary sign: -x^2 is -(x^2)), unary
// + and -, parentheses, sin cos tan asin acos atan sinh cosh tanh asinh acosh
// atanh exp log ln log10 log2 sqrt abs, pow(a,b), min(...) max(...). For anything
// else (comparisons, &&, ||, ?:, sum, avg, sign, rint, atan2) compile() returns
// nothing and muparser stays in charge. The text is muparser's to validate first:
// compile() assumes a formula muparser accepted, and FormulaField compares the two
// at sample points before trusting the program.
//
// Constants are folded, and affine terms in one variable (x*2+1, pi*(x+0.5), 4*x/2)
// become var * multiplier + constant, by muparser's own rules (its bytecode
// optimizer's), so that the two agree bit for bit on most polynomials. Elsewhere
// they agree to rounding: sin and cos are within 2 ulp of glibc's, and a^2, a^3,
// a^4 with a literal exponent are products (muparser's for a variable base only).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "opd/scalar_field.h"

namespace opd {

class BatchFormula {
 public:
  // The program of `formula`, or nullptr where the formula uses something this
  // compiler does not know or nests deeper than kMaxDepth pending operands.
  static std::unique_ptr<BatchFormula> compile(const std::string& formula);

  // out[k] = the formula at point k (z = 0 on a 2D batch). Allocates nothing;
  // safe to call concurrently.
  void values(const PointBatch& batch, double* out) const;

  // Exact first and second derivatives, by forward differentiation of the
  // program (each operand carries its value, gradient and Hessian): gradient
  // (df/dx, df/dy, df/dz) at gradient[3k..], Hessian (xx, yy, zz, xy, xz, yz)
  // at hessian[6k..]; either may be null. On a 2D batch the z components are 0.
  // Where f is not differentiable (abs at 0, min and max at a tie) the branch
  // that values() takes. Allocates nothing; safe to call concurrently.
  void derivatives(const PointBatch& batch, double* gradient, double* hessian) const;

  static constexpr int kMaxDepth = 24;  // operands pending at once (stack slots)

  enum class Op : std::uint8_t {
    kX, kY, kZ, kAffineX, kAffineY, kAffineZ, kConstant,  // push
    kNegate, kSquare, kCube, kFourth,                   // unary, in place
    kSin, kCos, kTan, kAsin, kAcos, kAtan, kSinh, kCosh, kTanh, kAsinh, kAcosh, kAtanh,
    kExp, kLog, kLog10, kLog2, kSqrt, kAbs,
    kAdd, kSubtract, kMultiply, kDivide, kPower, kMin, kMax  // binary: pop two, push one
  };
  struct Instruction {
    Op op;
    double constant = 0;    // kConstant's value; kAffine*: var * multiplier + constant
    double multiplier = 0;
  };

 private:
  std::vector<Instruction> program_;
};

}  // namespace opd
