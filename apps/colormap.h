// A perceptual colour map for the pictures: viridis (the matplotlib default,
// perceptually uniform, readable in grey and by colour-blind readers), from nine
// of its published control points, interpolated linearly in sRGB.
#pragma once

#include <string>

namespace opd::app {

struct Rgb {
  double r, g, b;  // in [0, 1]
};

// t in [0, 1] (clamped; NaN gives the low end): dark purple -> teal -> yellow.
Rgb viridis(double t);
// The nine control points, for SVG gradients that follow the map exactly.
constexpr int kViridisStops = 9;
Rgb viridis_stop(int k);  // k in [0, kViridisStops)
Rgb scaled(const Rgb& c, double factor);  // brightness times factor, clamped to [0, 1]
std::string hex(const Rgb& c);            // "#rrggbb"

// Where a value falls on a colour scale, in [0, 1]: linear, or logarithmic
// (values <= lo, including 0, map to 0).
struct ColourScale {
  double lo = 0, hi = 1;
  bool log = false;
  double operator()(double v) const;
};

}  // namespace opd::app
