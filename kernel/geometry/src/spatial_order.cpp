#include "opd/spatial_order.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <utility>

namespace opd {
namespace {

// Bits per axis of the Morton code: 64 bits hold D of them.
template <int D>
constexpr int kBits = D == 2 ? 31 : 21;

// x's bits spread to every D-th bit of the result (bit b to bit D b).
template <int D>
std::uint64_t spread_bits(std::uint64_t x) {
  std::uint64_t out = 0;
  for (int b = 0; b < kBits<D>; ++b) out |= ((x >> b) & 1u) << (D * b);
  return out;
}

}  // namespace

template <int D>
std::vector<int> spatial_order(const Points<D>& points) {
  const int n = int(points.cols());
  std::vector<int> order(n);
  if (n == 0) return order;
  Vec<D> lo = Vec<D>::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a)
      if (std::isfinite(points(a, i))) lo[a] = std::min(lo[a], points(a, i)), hi[a] = std::max(hi[a], points(a, i));
  constexpr double levels = double(std::uint64_t(1) << kBits<D>);
  Vec<D> scale;
  for (int a = 0; a < D; ++a) {
    if (!(lo[a] <= hi[a])) lo[a] = hi[a] = 0;  // no finite coordinate on this axis
    scale[a] = hi[a] > lo[a] ? (levels - 1) / (hi[a] - lo[a]) : 0.0;
  }
  std::vector<std::pair<std::uint64_t, int>> key(n);
  for (int i = 0; i < n; ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < D; ++a) {
      const double t = (points(a, i) - lo[a]) * scale[a];
      const double cell = t >= 0 ? std::min(t, levels - 1) : 0.0;  // NaN and below: 0
      code |= spread_bits<D>(std::uint64_t(cell)) << a;
    }
    key[i] = {code, i};
  }
  std::sort(key.begin(), key.end());
  for (int k = 0; k < n; ++k) order[k] = key[k].second;
  return order;
}

template std::vector<int> spatial_order<2>(const Points<2>&);
template std::vector<int> spatial_order<3>(const Points<3>&);

}  // namespace opd
