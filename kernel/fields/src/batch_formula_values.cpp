// BatchFormula::values: the program run over chunks of points.
#include <algorithm>
#include <cmath>

#include "batch_formula_ops.h"
#include "opd/batch_formula.h"
#include "opd/batch_trig.h"
#include "opd/simd.h"

namespace opd {

namespace batch_program {
namespace {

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

}  // namespace
}  // namespace batch_program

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

}  // namespace opd
