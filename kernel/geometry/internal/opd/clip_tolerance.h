// The on-plane tolerance of a clip by an unnormalized direction: a vertex
// whose distance above the plane, times |direction|, is below
// band * |direction| counts as on it. Given squared (band^2, |direction|^2),
// so the common test needs no square root; where their product leaves the
// normal range (coordinates beyond ~1e80 or below ~1e-80) the roots are
// taken apart instead (a squared product there overflowed to infinity, and
// every clip looked within rounding of its plane).
#pragma once

#include <cmath>
#include <limits>

namespace opd {

inline bool normal_product(double product) {
  return product >= std::numeric_limits<double>::min() && product <= std::numeric_limits<double>::max();
}

// sqrt(band2) * sqrt(scale2), with one square root where the product is normal.
inline double clip_tolerance(double band2, double scale2) {
  const double product = band2 * scale2;
  return normal_product(product) ? std::sqrt(product) : std::sqrt(band2) * std::sqrt(scale2);
}

// Whether above <= clip_tolerance(band2, scale2), without a square root where the product is normal.
inline bool within_clip_tolerance(double above, double band2, double scale2) {
  const double product = band2 * scale2;
  return normal_product(product) ? above * above <= product : above <= std::sqrt(band2) * std::sqrt(scale2);
}

}  // namespace opd
