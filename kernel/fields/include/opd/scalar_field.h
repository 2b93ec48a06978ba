// Scalar fields: the target function f and the density rho of an optimal power diagram.
//
// The integrator evaluates a field at thousands of quadrature points per cell, so the
// interface is batched: one virtual call per batch, never one per point. Points come in
// structure-of-arrays form, which is what the quadrature code produces and what a
// vectorizing compiler wants.
//
// Derivatives are optional. The defaults below are central finite differences of
// values(), evaluated in batches as well; compiled fields (builtin_fields.h) override
// them with closed forms.
#pragma once

#include <string>

#include <Eigen/Core>

namespace opd {

// Points in structure-of-arrays form: point k is (x[k], y[k], z[k]), k < size.
// z == nullptr means z = 0 everywhere: a 2D problem.
struct PointBatch {
  const double* x;
  const double* y;
  const double* z;
  int size;
};

// A function R^3 -> R (or R^2 -> R on 2D batches).
//
// Thread safety: every member is const and must be safe to call concurrently from
// several threads (OpenMP or not) on the same object. Implementations keep no shared
// mutable state other than per-thread scratch.
//
// 2D convention: on a batch with z == nullptr the field is a function of (x, y) on the
// plane z = 0; gradients() sets gz = 0 and hessians() sets zz = xz = yz = 0, for the
// built-in closed forms and the finite-difference defaults alike.
//
// Errors: evaluation never throws (it runs inside OpenMP regions). A point where the
// field is undefined yields NaN or Inf, which propagates; the integrator checks its
// results and reports the offending cell.
class ScalarField {
 public:
  virtual ~ScalarField() = default;

  // out[k] = f(x[k], y[k], z[k]) for k < batch.size.
  virtual void values(const PointBatch& batch, double* out) const = 0;

  // out[3k + 0..2] = (df/dx, df/dy, df/dz) at point k; out has 3 * batch.size entries.
  // Default: central differences of values() with step h = cbrt(eps) * max(1, |t|) on
  // each axis t (6e-6 for |t| <= 1). Rounding eps |f| / h plus truncation h^2/6 |f'''|
  // gives an absolute error of about 4e-11 |f| + 6e-12 |f'''| (for |t| <= 1), i.e.
  // roughly 10 significant digits for a smooth field of moderate size. It costs 2 values
  // per axis and point (4 in 2D, 6 in 3D).
  virtual void gradients(const PointBatch& batch, double* out) const;

  // out[6k + 0..5] = (f_xx, f_yy, f_zz, f_xy, f_xz, f_yz) at point k; out has
  // 6 * batch.size entries.
  // Default: second central differences of values() with step h = eps^(1/4) * max(1, |t|)
  // per axis (1.2e-4 for |t| <= 1): the three-point rule on the diagonal and the
  // four-point cross rule (f(+,+) - f(+,-) - f(-,+) + f(-,-)) / (4 h_a h_b) off it.
  // Rounding ~4 eps |f| / h^2 and truncation ~h^2/12 |f''''| balance near this step, for
  // an absolute error of at most about 6e-8 |f| + 1e-9 |f''''| (for |t| <= 1), i.e. about
  // 7 significant digits: adequate for metrics and anisotropy estimates, not for further
  // differentiation. It costs 9 values per point in 2D and 19 in 3D.
  virtual void hessians(const PointBatch& batch, double* out) const;

  // True when gradients() and hessians() are exact closed forms, not finite differences.
  virtual bool has_analytic_derivatives() const { return false; }

  // The length below which the field is not smooth: the pixel of an image,
  // the element of data on a mesh (image_field.h, mesh_field.h). 0 (the
  // default): smooth at every scale. The reference energy subdivides its
  // simplices towards this size when its error estimate asks for it
  // (reference_energy.h).
  virtual double feature_size() const { return 0; }

  // True when each values() call costs far more than its points: a function
  // in another language behind a lock (a Python callable and its GIL). The
  // energy (energy.h) then gathers the points of every cell of a pass and
  // calls values() once for all of them, from the thread that asked for the
  // energy, instead of once per cell from its worker threads. The results are
  // the same; only the batching differs.
  virtual bool prefers_whole_passes() const { return false; }

  // If this field is g(B y) for a field g and a linear map B, returns g and
  // sets `map` to B (in 2D its leading 2 x 2 block; the rest is ignored), else
  // nullptr. The integrator then builds its quadrature points at B y from the
  // mapped vertices of each simplex and evaluates g there, instead of mapping
  // every point.
  virtual const ScalarField* linear_preimage(Eigen::Matrix3d& map) const {
    (void)map;
    return nullptr;
  }

  // Human-readable definition, e.g. the formula text "x^2+y^2".
  virtual std::string description() const = 0;

  // Single-point convenience; each call is one virtual values() call, so do not use it
  // in hot loops.
  double value(double x, double y, double z = 0) const;
};

// The D x D Hessian packed at `h` in the layout of ScalarField::hessians
// (xx, yy, zz, xy, xz, yz); in 2D the z entries are ignored. The one place that
// knows the layout, for every caller that needs the matrix.
template <int D>
Eigen::Matrix<double, D, D> hessian_matrix(const double* h) {
  static_assert(D == 2 || D == 3, "2D or 3D");
  Eigen::Matrix<double, D, D> H;
  if constexpr (D == 2) {
    H << h[0], h[3], h[3], h[1];
  } else {
    H << h[0], h[3], h[4], h[3], h[1], h[5], h[4], h[5], h[2];
  }
  return H;
}

}  // namespace opd
