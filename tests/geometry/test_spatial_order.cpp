// spatial_order against an independent Morton comparison (Chan's
// most-significant-differing-bit test, no interleaved codes), and its
// locality on random points.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "opd/spatial_order.h"

using namespace opd;

namespace {

// msb(p) < msb(q), without computing either (Chan).
bool less_msb(std::uint32_t p, std::uint32_t q) { return p < q && p < (p ^ q); }

// Whether a's Morton code is below b's, for integer coordinates: the axis
// whose coordinates differ in the highest bit decides; at the same bit the
// later axis, whose bit is the more significant in the interleaving.
template <int D>
bool morton_less(const std::uint32_t* a, const std::uint32_t* b) {
  int axis = 0;
  std::uint32_t highest = 0;
  for (int k = 0; k < D; ++k) {
    const std::uint32_t x = a[k] ^ b[k];
    if (x != 0 && !less_msb(x, highest)) axis = k, highest = x;
  }
  return a[axis] < b[axis];
}

// Random integer points in [0, 2^m)^D, a point at 0 and one at the top
// corner (2^k - 1) / 2^(k - m) (k: spatial_order's bits per axis), so that
// its quantization is the exact shift c -> c 2^(k - m): the order must then
// be the Morton order of the integers (the corner counts as 2^m on each axis).
template <int D>
void check_against_comparison(int m, int n, std::uint64_t seed) {
  const int k = D == 2 ? 31 : 21;
  std::mt19937_64 g(seed);
  std::uniform_int_distribution<std::uint32_t> u(0, (1u << m) - 1);
  Points<D> p(D, n);
  std::vector<std::uint32_t> c(D * std::size_t(n));
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) c[D * i + a] = u(g), p(a, i) = c[D * i + a];
  const double top = (std::ldexp(1.0, k) - 1) / std::ldexp(1.0, k - m);
  for (int a = 0; a < D; ++a) p(a, 0) = c[a] = 0, p(a, 1) = top, c[D + a] = 1u << m;
  const std::vector<int> order = spatial_order<D>(p);
  int ties = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const std::uint32_t* a = &c[D * std::size_t(order[i])];
    const std::uint32_t* b = &c[D * std::size_t(order[i + 1])];
    CHECK_FALSE(morton_less<D>(b, a));  // non-decreasing along the order
    if (!morton_less<D>(a, b)) {        // equal points: by index
      ++ties;
      CHECK(order[i] < order[i + 1]);
    }
  }
  CHECK(order.front() == 0);
  CHECK(order.back() == 1);
  if (m <= 2) CHECK(ties > 0);
}

}  // namespace

TEST_CASE("spatial order is the Morton order (an independent comparison), ties by index") {
  check_against_comparison<2>(10, 2000, 1);
  check_against_comparison<3>(10, 2000, 2);
  check_against_comparison<2>(2, 200, 3);  // 16 distinct points: many ties
  check_against_comparison<3>(1, 200, 4);
}

TEST_CASE("spatial order: consecutive points are near, and odd input does not break it") {
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 20000;
  Points<2> p(2, n);
  for (int i = 0; i < n; ++i) p(0, i) = u(g), p(1, i) = u(g);
  const std::vector<int> order = spatial_order<2>(p);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> identity(n);
  std::iota(identity.begin(), identity.end(), 0);
  CHECK(sorted == identity);
  double along = 0, given = 0;
  for (int k = 0; k + 1 < n; ++k) {
    along += (p.col(order[k + 1]) - p.col(order[k])).norm();
    given += (p.col(k + 1) - p.col(k)).norm();
  }
  // Random order: mean step ~0.52; a Z curve over n points ~1/sqrt(n) times a small factor.
  MESSAGE("mean step " << along / (n - 1) << " along the curve, " << given / (n - 1) << " as given");
  CHECK(along / (n - 1) < 3 / std::sqrt(double(n)));
  CHECK(given / (n - 1) > 0.4);

  Points<3> odd(3, 4);
  odd << 0, 1, std::numeric_limits<double>::quiet_NaN(), 2,  //
      5, 5, 5, 5,                                              //
      -1e300, 1e300, 0, std::numeric_limits<double>::infinity();
  std::vector<int> o = spatial_order<3>(odd);
  std::sort(o.begin(), o.end());
  CHECK(o == std::vector<int>{0, 1, 2, 3});
  CHECK(spatial_order<2>(Points<2>(2, 0)).empty());
}
