// The 3D sample sums (fit_sums3, squared_error_sum3, best_fit.h): against
// plain long-double sums of the same terms, for every remainder of the
// eight-sample groups, and their propagation of a bad sample (the energy
// finds non-finite f values by it, energy.cpp).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "opd/best_fit.h"

using namespace opd;

namespace {

struct SampleSumsCase {
  std::vector<double> x, y, z, w, f;
  int size() const { return int(w.size()); }
};

SampleSumsCase sample_sums_case(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), positive(0.01, 1);
  SampleSumsCase c;
  for (int k = 0; k < n; ++k) {
    c.x.push_back(0.3 + 0.1 * u(rng));
    c.y.push_back(-0.2 + 0.1 * u(rng));
    c.z.push_back(0.7 + 0.1 * u(rng));
    c.w.push_back(1e-4 * positive(rng));
    c.f.push_back(std::sin(3 * c.x.back()) + c.y.back() * c.z.back());
  }
  return c;
}

}  // namespace

TEST_CASE("3D sample sums equal long-double sums of the same terms, for every group remainder") {
  const double cx = 0.31, cy = -0.18, cz = 0.69, s = 1 / 0.17;
  const double value = 0.9, gx = 2.1, gy = -0.4, gz = 0.3;
  for (int n : {0, 1, 2, 7, 8, 9, 15, 16, 17, 63, 403}) {
    CAPTURE(n);
    const SampleSumsCase c = sample_sums_case(n, 100 + n);
    long double exact[14] = {}, magnitude[14] = {}, error = 0, error_magnitude = 0;
    for (int k = 0; k < n; ++k) {
      const long double w = c.w[k], u = (c.x[k] - cx) * s, v = (c.y[k] - cy) * s, t = (c.z[k] - cz) * s, f = c.f[k];
      const long double term[14] = {w, w * u, w * v, w * t, w * u * u, w * v * u, w * v * v, w * t * u, w * t * v,
                                    w * t * t, w * f, w * u * f, w * v * f, w * t * f};
      for (int q = 0; q < 14; ++q) {
        exact[q] += term[q];
        magnitude[q] += std::abs(term[q]);
      }
      const long double r = f - (value + gx * (c.x[k] - cx) + gy * (c.y[k] - cy) + gz * (c.z[k] - cz));
      error += w * r * r;
      error_magnitude += w * r * r;
    }
    double sums[14];
    fit_sums3(c.x.data(), c.y.data(), c.z.data(), c.w.data(), c.f.data(), n, cx, cy, cz, s, sums);
    for (int q = 0; q < 14; ++q) {
      CAPTURE(q);
      CHECK(std::abs(sums[q] - double(exact[q])) <= 1e-14 * double(magnitude[q]));
    }
    const double e = squared_error_sum3(c.x.data(), c.y.data(), c.z.data(), c.w.data(), c.f.data(), n, cx, cy, cz,
                                        value, gx, gy, gz);
    CHECK(std::abs(e - double(error)) <= 1e-13 * double(error_magnitude));
    if (n == 0) {
      CHECK(e == 0);
      for (double v : sums) CHECK(v == 0);
    }
  }
}

TEST_CASE("3D sample sums: one non-finite f makes every f sum and the squared error non-finite") {
  for (int n : {1, 8, 13, 40}) {
    for (int bad_at : {0, n / 2, n - 1}) {
      for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity()}) {
        CAPTURE(n);
        CAPTURE(bad_at);
        CAPTURE(bad);
        SampleSumsCase c = sample_sums_case(n, 7);
        c.f[bad_at] = bad;
        double sums[14];
        fit_sums3(c.x.data(), c.y.data(), c.z.data(), c.w.data(), c.f.data(), n, 0.3, -0.2, 0.7, 5.0, sums);
        for (int q = 0; q < 10; ++q) CHECK(std::isfinite(sums[q]));  // the geometric sums do not read f
        CHECK(!std::isfinite(sums[10]));
        CHECK(!std::isfinite(squared_error_sum3(c.x.data(), c.y.data(), c.z.data(), c.w.data(), c.f.data(), n, 0.3,
                                                -0.2, 0.7, 0.5, 1.0, 1.0, 1.0)));
      }
    }
  }
}
