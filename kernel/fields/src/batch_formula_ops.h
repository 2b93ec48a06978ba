// The operations of a batch program (opd/batch_formula.h), shared by its
// compiler (which folds constants with them), its value pass and its
// derivative pass.
#pragma once

#include <cmath>

#include "opd/batch_formula.h"

namespace opd::batch_program {

using Op = BatchFormula::Op;
using Instruction = BatchFormula::Instruction;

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
inline double minimum(double a, double b) { return b < a ? b : a; }
inline double maximum(double a, double b) { return a < b ? b : a; }

inline double apply_unary(Op op, double a) {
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

inline double apply_binary(Op op, double a, double b) {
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

}  // namespace opd::batch_program
