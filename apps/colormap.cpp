#include "colormap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace opd::app {
namespace {

// viridis at t = 0, 1/8, ..., 1 (matplotlib's _viridis_data, rounded to 8 bits).
constexpr unsigned char kStops[kViridisStops][3] = {
    {0x44, 0x01, 0x54}, {0x47, 0x2d, 0x7b}, {0x3b, 0x52, 0x8b}, {0x2c, 0x72, 0x8e}, {0x21, 0x91, 0x8c},
    {0x28, 0xae, 0x80}, {0x5e, 0xc9, 0x62}, {0xad, 0xdc, 0x30}, {0xfd, 0xe7, 0x25}};

}  // namespace

Rgb viridis_stop(int k) {
  k = std::clamp(k, 0, kViridisStops - 1);
  return {kStops[k][0] / 255.0, kStops[k][1] / 255.0, kStops[k][2] / 255.0};
}

Rgb viridis(double t) {
  if (!(t > 0)) return viridis_stop(0);
  if (t >= 1) return viridis_stop(kViridisStops - 1);
  const double u = t * (kViridisStops - 1);
  const int k = std::min(int(u), kViridisStops - 2);
  const double s = u - k;
  const Rgb a = viridis_stop(k), b = viridis_stop(k + 1);
  return {a.r + s * (b.r - a.r), a.g + s * (b.g - a.g), a.b + s * (b.b - a.b)};
}

Rgb scaled(const Rgb& c, double factor) {
  auto f = [&](double v) { return std::clamp(v * factor, 0.0, 1.0); };
  return {f(c.r), f(c.g), f(c.b)};
}

std::string hex(const Rgb& c) {
  auto byte = [](double v) { return int(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return text;
}

double ColourScale::operator()(double v) const {
  if (!(hi > lo)) return 0.5;
  if (log) {
    if (!(v > lo)) return 0;
    return std::clamp(std::log(v / lo) / std::log(hi / lo), 0.0, 1.0);
  }
  return std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
}

}  // namespace opd::app
