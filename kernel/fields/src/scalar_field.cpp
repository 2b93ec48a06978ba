#include "opd/scalar_field.h"

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <limits>

namespace opd {

namespace {

// Points processed per inner values() call by the finite-difference defaults. The
// perturbed points of one chunk live on the stack (at most 19 per point in 3D), so a
// chunk costs 4 * 19 * 32 doubles = 19 KiB of stack and one virtual call.
constexpr int kChunk = 32;
constexpr int kMaxHessianStencil = 19;   // 1 centre + 6 axis points + 3 pairs * 4 corners
constexpr int kMaxGradientStencil = 6;   // 2 per axis

// Base steps: the rounding/truncation optimum of the first central difference is
// eps^(1/3), of the second differences eps^(1/4) (see scalar_field.h).
const double kGradientStep = std::cbrt(std::numeric_limits<double>::epsilon());
const double kHessianStep = std::sqrt(std::sqrt(std::numeric_limits<double>::epsilon()));

// Scratch for one chunk of perturbed points.
template <int kPerPoint>
struct StencilScratch {
  double x[kPerPoint * kChunk];
  double y[kPerPoint * kChunk];
  double z[kPerPoint * kChunk];
  double f[kPerPoint * kChunk];
  int size = 0;

  void push(double px, double py, double pz) {
    x[size] = px;
    y[size] = py;
    z[size] = pz;
    ++size;
  }
  // Evaluates every pushed point with one virtual call; 2D batches stay 2D.
  void evaluate(const ScalarField& field, bool is_3d) {
    const PointBatch batch{x, y, is_3d ? z : nullptr, size};
    field.values(batch, f);
  }
};

double scaled_step(double base, double t) { return base * std::max(1.0, std::abs(t)); }

}  // namespace

double ScalarField::value(double x, double y, double z) const {
  const PointBatch batch{&x, &y, &z, 1};
  double out = 0;
  values(batch, &out);
  return out;
}

void ScalarField::gradients(const PointBatch& batch, double* out) const {
  const bool is_3d = batch.z != nullptr;
  const int dim = is_3d ? 3 : 2;
  StencilScratch<kMaxGradientStencil> scratch;
  // Actual distance between the two evaluation points of each axis: t + h and t - h are
  // rounded, so dividing by (t + h) - (t - h) instead of 2h removes the rounding of the
  // step from the quotient.
  double spread[3 * kChunk];

  for (int start = 0; start < batch.size; start += kChunk) {
    const int n = std::min(kChunk, batch.size - start);
    scratch.size = 0;
    for (int k = 0; k < n; ++k) {
      const int i = start + k;
      const double p[3] = {batch.x[i], batch.y[i], is_3d ? batch.z[i] : 0.0};
      for (int axis = 0; axis < dim; ++axis) {
        const double h = scaled_step(kGradientStep, p[axis]);
        const double plus = p[axis] + h;
        const double minus = p[axis] - h;
        spread[3 * k + axis] = plus - minus;
        double q[3] = {p[0], p[1], p[2]};
        q[axis] = plus;
        scratch.push(q[0], q[1], q[2]);
        q[axis] = minus;
        scratch.push(q[0], q[1], q[2]);
      }
    }
    scratch.evaluate(*this, is_3d);

    for (int k = 0; k < n; ++k) {
      double* g = out + 3 * static_cast<std::ptrdiff_t>(start + k);
      const double* f = scratch.f + 2 * dim * k;
      for (int axis = 0; axis < dim; ++axis) {
        g[axis] = (f[2 * axis] - f[2 * axis + 1]) / spread[3 * k + axis];
      }
      if (!is_3d) g[2] = 0.0;
    }
  }
}

void ScalarField::hessians(const PointBatch& batch, double* out) const {
  const bool is_3d = batch.z != nullptr;
  const int dim = is_3d ? 3 : 2;
  const int pair_count = is_3d ? 3 : 1;
  // Pair p couples axes kPairs[p][0] and kPairs[p][1]; its result goes to entry 3 + p of
  // the (xx, yy, zz, xy, xz, yz) layout.
  static constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const int per_point = 1 + 2 * dim + 4 * pair_count;

  StencilScratch<kMaxHessianStencil> scratch;
  double step_plus[3 * kChunk];   // (t + h) - t, exact by Sterbenz's lemma
  double step_minus[3 * kChunk];  // t - (t - h)

  for (int start = 0; start < batch.size; start += kChunk) {
    const int n = std::min(kChunk, batch.size - start);
    scratch.size = 0;
    for (int k = 0; k < n; ++k) {
      const int i = start + k;
      const double p[3] = {batch.x[i], batch.y[i], is_3d ? batch.z[i] : 0.0};
      double plus[3] = {0, 0, 0};
      double minus[3] = {0, 0, 0};
      for (int axis = 0; axis < dim; ++axis) {
        const double h = scaled_step(kHessianStep, p[axis]);
        plus[axis] = p[axis] + h;
        minus[axis] = p[axis] - h;
        step_plus[3 * k + axis] = plus[axis] - p[axis];
        step_minus[3 * k + axis] = p[axis] - minus[axis];
      }
      // Stencil order per point: centre; (+a, -a) for each axis; then for each pair
      // (++, +-, -+, --).
      scratch.push(p[0], p[1], p[2]);
      for (int axis = 0; axis < dim; ++axis) {
        double q[3] = {p[0], p[1], p[2]};
        q[axis] = plus[axis];
        scratch.push(q[0], q[1], q[2]);
        q[axis] = minus[axis];
        scratch.push(q[0], q[1], q[2]);
      }
      for (int pair = 0; pair < pair_count; ++pair) {
        const int a = kPairs[pair][0];
        const int b = kPairs[pair][1];
        for (int corner = 0; corner < 4; ++corner) {
          double q[3] = {p[0], p[1], p[2]};
          q[a] = (corner < 2) ? plus[a] : minus[a];
          q[b] = (corner % 2 == 0) ? plus[b] : minus[b];
          scratch.push(q[0], q[1], q[2]);
        }
      }
    }
    scratch.evaluate(*this, is_3d);

    for (int k = 0; k < n; ++k) {
      double* h = out + 6 * static_cast<std::ptrdiff_t>(start + k);
      const double* f = scratch.f + per_point * k;
      const double centre = f[0];
      for (int axis = 0; axis < dim; ++axis) {
        // Three-point second difference on the (possibly slightly uneven) actual steps.
        const double hp = step_plus[3 * k + axis];
        const double hm = step_minus[3 * k + axis];
        const double fp = f[1 + 2 * axis];
        const double fm = f[2 + 2 * axis];
        h[axis] = 2.0 * ((fp - centre) / hp - (centre - fm) / hm) / (hp + hm);
      }
      if (!is_3d) h[2] = 0.0;
      const double* corners = f + 1 + 2 * dim;
      for (int pair = 0; pair < pair_count; ++pair) {
        const int a = kPairs[pair][0];
        const int b = kPairs[pair][1];
        const double* c = corners + 4 * pair;
        const double width_a = step_plus[3 * k + a] + step_minus[3 * k + a];
        const double width_b = step_plus[3 * k + b] + step_minus[3 * k + b];
        h[3 + pair] = ((c[0] - c[1]) - (c[2] - c[3])) / (width_a * width_b);
      }
      if (!is_3d) {
        h[4] = 0.0;
        h[5] = 0.0;
      }
    }
  }
}

}  // namespace opd
