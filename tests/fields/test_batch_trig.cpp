// sin_batch / cos_batch (kernel/fields/internal/opd/batch_trig.h) against glibc's std::sin and
// std::cos: within 2 units in the last place plus the reduction's own error
// (pi/2 known to 118 bits: about 1e-31 per quarter turn), which shows only
// beside a zero of the function.
#include "opd/batch_trig.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

double ulp_of(double value) {
  const double a = std::abs(value);
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}

// Worst |ours - glibc| over x in units of 2 ulp(glibc) + turns * 1e-31,
// for cos if `cosine`, else sin; at most 1 passes.
double worst_error(const std::vector<double>& x, bool cosine) {
  std::vector<double> ours(x.size());
  if (cosine)
    opd::cos_batch(x.data(), ours.data(), std::ptrdiff_t(x.size()));
  else
    opd::sin_batch(x.data(), ours.data(), std::ptrdiff_t(x.size()));
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double exact = cosine ? std::cos(x[i]) : std::sin(x[i]);
    const double turns = std::abs(x[i]) / (std::acos(-1.0) / 2) + 1;
    const double allowed = 2 * ulp_of(exact) + turns * 1e-31;
    worst = std::max(worst, std::abs(ours[i] - exact) / allowed);
  }
  return worst;
}

std::vector<double> uniform(double half_width, int count, unsigned seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> u(-half_width, half_width);
  std::vector<double> x(count);
  for (double& v : x) v = u(random);
  return x;
}

}  // namespace

TEST_CASE("sin_batch and cos_batch agree with std::sin and std::cos") {
  for (const double half_width : {1.0, 8.0, 1e3, 1e5}) {
    const std::vector<double> x = uniform(half_width, 20000, 7);
    CHECK(worst_error(x, false) <= 1);
    CHECK(worst_error(x, true) <= 1);
  }
}

TEST_CASE("sin_batch and cos_batch beside multiples of pi/2") {
  // The doubles nearest k pi/2 and their neighbours: where the reduction
  // cancels nearly every bit, and where the quadrant changes.
  std::vector<double> x;
  const double half_pi = std::acos(-1.0) / 2;
  for (int k = -200; k <= 200; ++k) {
    double v = k * half_pi;
    for (int step = 0; step < 4; ++step) v = std::nextafter(v, -1e300);
    for (int step = 0; step < 9; ++step, v = std::nextafter(v, 1e300)) x.push_back(v);
    x.push_back(k * half_pi + 0.25 * half_pi);  // quadrant boundaries of the polynomials
    x.push_back(k * half_pi - 0.5 * half_pi);
  }
  CHECK(worst_error(x, false) <= 1);
  CHECK(worst_error(x, true) <= 1);
}

TEST_CASE("sin_batch and cos_batch hand large and non-finite arguments to std::sin and std::cos") {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> x = {1e5 + 1, -3e7, 1e22, std::numeric_limits<double>::max(), inf, -inf,
                                 std::numeric_limits<double>::quiet_NaN(), 0.5};
  std::vector<double> s(x.size()), c(x.size());
  opd::sin_batch(x.data(), s.data(), std::ptrdiff_t(x.size()));
  opd::cos_batch(x.data(), c.data(), std::ptrdiff_t(x.size()));
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    if (std::isfinite(x[i])) {
      CHECK(s[i] == std::sin(x[i]));
      CHECK(c[i] == std::cos(x[i]));
    } else {
      CHECK(std::isnan(s[i]));
      CHECK(std::isnan(c[i]));
    }
  }
  CHECK(std::abs(s.back() - std::sin(0.5)) <= 2 * ulp_of(std::sin(0.5)));
}

TEST_CASE("sin_batch gives every element the same value whatever the batch length") {
  // Lengths that leave the vector loop a remainder, or run it not at all.
  const std::vector<double> x = uniform(4.0, 131, 3);
  std::vector<double> whole(x.size()), piece(x.size());
  opd::sin_batch(x.data(), whole.data(), std::ptrdiff_t(x.size()));
  for (const int length : {1, 2, 3, 5, 64, 127}) {
    for (std::size_t begin = 0; begin < x.size(); begin += length) {
      const std::ptrdiff_t count = std::min<std::ptrdiff_t>(length, std::ptrdiff_t(x.size() - begin));
      opd::sin_batch(x.data() + begin, piece.data() + begin, count);
    }
    CHECK(piece == whole);
  }
  opd::sin_batch(x.data(), piece.data(), 0);  // no element: nothing read or written
}
