// BatchFormula::derivatives: forward differentiation of the program, each
// operand carrying its value, gradient and Hessian.
#include <algorithm>
#include <cmath>

#include "batch_formula_ops.h"
#include "opd/batch_formula.h"
#include "opd/simd.h"

namespace opd {

namespace batch_program {
namespace {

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

}  // namespace
}  // namespace batch_program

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
