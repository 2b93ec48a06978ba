// The ScalarField interface: single-point calls and the finite-difference defaults,
// checked on test-local fields whose derivatives are written out here.
#include <doctest/doctest.h>

#include "fields/field_test_points.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "opd/scalar_field.h"

namespace {

// f = exp(x/2) sin(2y) + x^2 y z^3 + cos(z): smooth, non-polynomial, all six Hessian
// entries non-zero in general.
class SmoothField final : public opd::ScalarField {
 public:
  void values(const opd::PointBatch& batch, double* out) const override {
    ++calls;
    for (int k = 0; k < batch.size; ++k) {
      const double x = batch.x[k];
      const double y = batch.y[k];
      const double z = batch.z ? batch.z[k] : 0.0;
      out[k] = std::exp(0.5 * x) * std::sin(2 * y) + x * x * y * z * z * z + std::cos(z);
    }
  }
  std::string description() const override { return "exp(x/2)*sin(2*y)+x^2*y*z^3+cos(z)"; }

  static void gradient(double x, double y, double z, double* g) {
    const double e = std::exp(0.5 * x);
    g[0] = 0.5 * e * std::sin(2 * y) + 2 * x * y * z * z * z;
    g[1] = 2 * e * std::cos(2 * y) + x * x * z * z * z;
    g[2] = 3 * x * x * y * z * z - std::sin(z);
  }
  static void hessian(double x, double y, double z, double* h) {
    const double e = std::exp(0.5 * x);
    h[0] = 0.25 * e * std::sin(2 * y) + 2 * y * z * z * z;  // xx
    h[1] = -4 * e * std::sin(2 * y);                         // yy
    h[2] = 6 * x * x * y * z - std::cos(z);                  // zz
    h[3] = e * std::cos(2 * y) + 2 * x * z * z * z;          // xy
    h[4] = 6 * x * y * z * z;                                // xz
    h[5] = 3 * x * x * z * z;                                // yz
  }

  mutable int calls = 0;  // not thread-safe; these tests are single-threaded
};

// |p|^2, to check the step scaling at large coordinates.
class SquaredNorm final : public opd::ScalarField {
 public:
  void values(const opd::PointBatch& batch, double* out) const override {
    for (int k = 0; k < batch.size; ++k) {
      const double z = batch.z ? batch.z[k] : 0.0;
      out[k] = batch.x[k] * batch.x[k] + batch.y[k] * batch.y[k] + z * z;
    }
  }
  std::string description() const override { return "x^2+y^2+z^2"; }
};

// NaN where x > 0.5.
class PartialField final : public opd::ScalarField {
 public:
  void values(const opd::PointBatch& batch, double* out) const override {
    for (int k = 0; k < batch.size; ++k) out[k] = batch.x[k] > 0.5 ? std::nan("") : batch.x[k];
  }
  std::string description() const override { return "partial"; }
};

using opd::test::SamplePoints;
using opd::test::random_points;

}  // namespace

TEST_CASE("ScalarField::value is one values() call at (x, y, z), z defaulting to 0") {
  SmoothField f;
  const double x = 0.3, y = -0.4, z = 0.7;
  const double expected = std::exp(0.15) * std::sin(-0.8) + 0.09 * -0.4 * 0.343 + std::cos(0.7);
  CHECK(f.value(x, y, z) == doctest::Approx(expected).epsilon(1e-15));
  CHECK(f.value(x, y) == doctest::Approx(std::exp(0.15) * std::sin(-0.8) + 1.0).epsilon(1e-15));
  CHECK(f.calls == 2);
}

TEST_CASE("default gradients: central differences to about 1e-10") {
  SmoothField f;
  const SamplePoints p = random_points(200, 1.0, 1);
  std::vector<double> g(3 * p.x.size());
  f.gradients(p.batch3(), g.data());
  double worst = 0;
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    double exact[3];
    SmoothField::gradient(p.x[k], p.y[k], p.z[k], exact);
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(g[3 * k + a] - exact[a]) / (1 + std::abs(exact[a])));
  }
  CHECK(worst < 1e-9);
  CHECK(worst > 0);  // it is a finite difference, not a copy of the closed form
}

TEST_CASE("default hessians: second central differences to about 1e-8") {
  SmoothField f;
  const SamplePoints p = random_points(200, 1.0, 2);
  std::vector<double> h(6 * p.x.size());
  f.hessians(p.batch3(), h.data());
  double worst = 0;
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    double exact[6];
    SmoothField::hessian(p.x[k], p.y[k], p.z[k], exact);
    for (int a = 0; a < 6; ++a) worst = std::max(worst, std::abs(h[6 * k + a] - exact[a]) / (1 + std::abs(exact[a])));
  }
  CHECK(worst < 1e-6);
}

TEST_CASE("default derivatives on a 2D batch: (x, y) part at z = 0, z components zero") {
  SmoothField f;
  const SamplePoints p = random_points(50, 1.0, 3);
  // NaN-filled, so that an entry left unwritten fails.
  std::vector<double> g(3 * p.x.size(), std::nan("")), h(6 * p.x.size(), std::nan(""));
  f.gradients(p.batch2(), g.data());
  f.hessians(p.batch2(), h.data());
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    double eg[3], eh[6];
    SmoothField::gradient(p.x[k], p.y[k], 0.0, eg);
    SmoothField::hessian(p.x[k], p.y[k], 0.0, eh);
    CHECK(g[3 * k + 0] == doctest::Approx(eg[0]).epsilon(1e-9));
    CHECK(g[3 * k + 1] == doctest::Approx(eg[1]).epsilon(1e-9));
    CHECK(g[3 * k + 2] == 0.0);
    CHECK(h[6 * k + 0] == doctest::Approx(eh[0]).epsilon(1e-6));
    CHECK(h[6 * k + 1] == doctest::Approx(eh[1]).epsilon(1e-6));
    CHECK(h[6 * k + 3] == doctest::Approx(eh[3]).epsilon(1e-6));
    CHECK(h[6 * k + 2] == 0.0);
    CHECK(h[6 * k + 4] == 0.0);
    CHECK(h[6 * k + 5] == 0.0);
  }
}

TEST_CASE("default derivatives scale the step with |coordinate|") {
  // At |t| ~ 1e3, with |f| ~ 3e6, an unscaled step would lose about 3 digits to rounding
  // in the gradient (error eps |f| / h) and 6 in the Hessian (eps |f| / h^2); the step
  // scaled by |t| keeps both. (The scaling is per axis: a small coordinate next to large
  // ones keeps a small step and the absolute error eps |f| / h of the model.)
  SquaredNorm f;
  const std::vector<double> x = {1000.25, -2000.5, 1500.5};
  const std::vector<double> y = {-1500.75, 1003.25, 4096.125};
  const std::vector<double> z = {999.5, -1200.125, -3000.0};
  const opd::PointBatch batch{x.data(), y.data(), z.data(), 3};
  double g[9], h[18];
  f.gradients(batch, g);
  f.hessians(batch, h);
  for (int k = 0; k < 3; ++k) {
    CHECK(g[3 * k + 0] == doctest::Approx(2 * x[k]).epsilon(1e-9));
    CHECK(g[3 * k + 1] == doctest::Approx(2 * y[k]).epsilon(1e-9));
    CHECK(g[3 * k + 2] == doctest::Approx(2 * z[k]).epsilon(1e-9));
    for (int a = 0; a < 3; ++a) CHECK(h[6 * k + a] == doctest::Approx(2.0).epsilon(1e-6));
    for (int a = 3; a < 6; ++a) CHECK(std::abs(h[6 * k + a]) < 1e-6);
  }
}

TEST_CASE("default derivatives evaluate in batches and do not depend on the batch split") {
  SmoothField f;
  const SamplePoints p = random_points(1000, 1.0, 4);
  std::vector<double> g(3000), h(6000);
  f.calls = 0;
  f.gradients(p.batch3(), g.data());
  CHECK(f.calls < 100);  // one values() call per chunk of points, not per point
  f.calls = 0;
  f.hessians(p.batch3(), h.data());
  CHECK(f.calls < 100);
  for (std::size_t k = 0; k < p.x.size(); k += 37) {
    const opd::PointBatch one{&p.x[k], &p.y[k], &p.z[k], 1};
    double g1[3], h1[6];
    f.gradients(one, g1);
    f.hessians(one, h1);
    for (int a = 0; a < 3; ++a) CHECK(g1[a] == g[3 * k + a]);
    for (int a = 0; a < 6; ++a) CHECK(h1[a] == h[6 * k + a]);
  }
}

TEST_CASE("default derivatives: empty batch, NaN propagates without throwing") {
  SmoothField f;
  f.calls = 0;
  const opd::PointBatch empty{nullptr, nullptr, nullptr, 0};
  f.gradients(empty, nullptr);
  f.hessians(empty, nullptr);
  CHECK(f.calls == 0);
  CHECK_FALSE(f.has_analytic_derivatives());

  PartialField partial;
  const double x[2] = {0.0, 0.9}, y[2] = {0.0, 0.0};
  const opd::PointBatch batch{x, y, nullptr, 2};
  double g[6], h[12];
  partial.gradients(batch, g);
  partial.hessians(batch, h);
  CHECK(g[0] == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(std::isnan(g[3]));
  CHECK(std::isnan(h[6]));
}

namespace {

// f = y^T A y / 2 with a symmetric A whose entries all differ: its Hessian is A.
class Quadratic final : public opd::ScalarField {
 public:
  Eigen::Matrix3d A = (Eigen::Matrix3d() << 2, 1, 4, 1, -3, 5, 4, 5, 6).finished();
  void values(const opd::PointBatch& batch, double* out) const override {
    for (int k = 0; k < batch.size; ++k) {
      const Eigen::Vector3d p(batch.x[k], batch.y[k], batch.z ? batch.z[k] : 0.0);
      out[k] = 0.5 * p.dot(A * p);
    }
  }
  std::string description() const override { return "quadratic"; }
};

}  // namespace

TEST_CASE("hessian_matrix unpacks the hessians() layout into the field's Hessian matrix") {
  const Quadratic f;
  const double x[2] = {0.3, -0.7}, y[2] = {0.1, 0.4}, z[2] = {-0.2, 0.9};
  double h[12];
  f.hessians(opd::PointBatch{x, y, z, 2}, h);
  for (int k = 0; k < 2; ++k) CHECK((opd::hessian_matrix<3>(&h[6 * k]) - f.A).norm() < 1e-6);
  // 2D batch: the field on z = 0, whose Hessian is A's upper-left block.
  f.hessians(opd::PointBatch{x, y, nullptr, 2}, h);
  for (int k = 0; k < 2; ++k) CHECK((opd::hessian_matrix<2>(&h[6 * k]) - f.A.topLeftCorner<2, 2>()).norm() < 1e-6);
  // The layout itself, on exact values: (xx, yy, zz, xy, xz, yz).
  const double packed[6] = {1, 2, 3, 4, 5, 6};
  CHECK(opd::hessian_matrix<3>(packed) == (Eigen::Matrix3d() << 1, 4, 5, 4, 2, 6, 5, 6, 3).finished());
  CHECK(opd::hessian_matrix<2>(packed) == (Eigen::Matrix2d() << 1, 4, 4, 2).finished());
}
