// Sine and cosine of arrays, in loops the compiler vectorizes.
//
// std::sin and std::cos are scalar calls (~18 ns each here): on Fig. 8's
// sin(pi(x+0.5))cos(pi y) they were 38% of a run. These reduce the argument by
// multiples of pi/2 (Cody-Waite, pi/2 in three parts of 33 bits, so k * part is
// exact for |k| < 2^20) and evaluate fdlibm's minimax polynomials for sin and
// cos on [-pi/4, pi/4], both for every lane, the quadrant selecting one by
// arithmetic (0 and 1 times a finite value: exact) instead of a branch. Within
// 2 ulp of glibc's (tests/kernel/test_batch_trig.cpp). Arguments beyond
// kReducedLimit, or not finite, take std::sin / std::cos.
#pragma once

#include <cmath>
#include <cstddef>

#include "opd/simd.h"

namespace opd {
namespace batch_trig {

// fdlibm k_sin.c / k_cos.c: sin r = r + r^3 S(r^2), cos r = 1 - r^2/2 + r^4 C(r^2).
constexpr double kS1 = -1.66666666666666324348e-01, kS2 = 8.33333333332248946124e-03,
                 kS3 = -1.98412698298579493134e-04, kS4 = 2.75573137070700676789e-06,
                 kS5 = -2.50507602534068634195e-08, kS6 = 1.58969099521155010221e-10;
constexpr double kC1 = 4.16666666666666019037e-02, kC2 = -1.38888888888741095749e-03,
                 kC3 = 2.48015872894767294178e-05, kC4 = -2.75573143513906633035e-07,
                 kC5 = 2.08757232129817482790e-09, kC6 = -1.13596475577881948265e-11;
constexpr double kTwoOverPi = 6.36619772367581382433e-01;
// pi/2 = kHalfPi1 + kHalfPi2 + kHalfPi3 (+ 8.5e-32), the first two of 33 bits.
constexpr double kHalfPi1 = 1.57079632673412561417e+00, kHalfPi2 = 6.07710050630396597660e-11,
                 kHalfPi3 = 2.02226624871116645580e-21;
// Adding and subtracting 1.5 * 2^52 rounds a double below 2^51 to an integer.
constexpr double kRoundToInteger = 6755399441055744.0;
constexpr double kReducedLimit = 1e5;

inline double round_to_integer(double t) { return (t + kRoundToInteger) - kRoundToInteger; }

// out[i] = sin(x[i] + quarter_turns * pi/2) for quarter_turns 0 (sin) or 1 (cos).
inline void sin_by_quadrant(const double* x, double* out, std::ptrdiff_t n, double quarter_turns) {
  OPD_SIMD()
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const double v = x[i];
    const double k = round_to_integer(v * kTwoOverPi);
    const double r = ((v - k * kHalfPi1) - k * kHalfPi2) - k * kHalfPi3;
    const double z = r * r;
    const double s = r + r * z * (kS1 + z * (kS2 + z * (kS3 + z * (kS4 + z * (kS5 + z * kS6)))));
    const double c = 1 - 0.5 * z + z * z * (kC1 + z * (kC2 + z * (kC3 + z * (kC4 + z * (kC5 + z * kC6)))));
    // Quadrant q = k + quarter_turns (mod 4): sin, cos, -sin, -cos of r.
    const double q = k + quarter_turns;
    const double half = round_to_integer(0.5 * q - 0.25);  // floor(q / 2)
    const double odd = q - 2 * half;                        // q mod 2
    const double negative = half - 2 * round_to_integer(0.5 * half - 0.25);  // floor(q / 2) mod 2
    out[i] = (1 - 2 * negative) * (odd * c + (1 - odd) * s);
  }
  for (std::ptrdiff_t i = 0; i < n; ++i)
    if (!(std::abs(x[i]) <= kReducedLimit)) out[i] = quarter_turns == 0 ? std::sin(x[i]) : std::cos(x[i]);
}

}  // namespace batch_trig

// out[i] = sin(x[i]) and cos(x[i]); out must not alias x.
inline void sin_batch(const double* x, double* out, std::ptrdiff_t n) {
  batch_trig::sin_by_quadrant(x, out, n, 0);
}
inline void cos_batch(const double* x, double* out, std::ptrdiff_t n) {
  batch_trig::sin_by_quadrant(x, out, n, 1);
}

}  // namespace opd
