// Random sample points for the scalar-field suites, in structure-of-arrays form.
#pragma once

#include <random>
#include <vector>

#include "opd/scalar_field.h"

namespace opd::test {

struct SamplePoints {
  std::vector<double> x, y, z;
  int size() const { return static_cast<int>(x.size()); }
  PointBatch batch3() const { return {x.data(), y.data(), z.data(), size()}; }
  PointBatch batch2() const { return {x.data(), y.data(), nullptr, size()}; }
};

// n points uniform in [-half_width, half_width]^3.
inline SamplePoints random_points(int n, double half_width, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half_width, half_width);
  SamplePoints p;
  for (int i = 0; i < n; ++i) {
    p.x.push_back(u(rng));
    p.y.push_back(u(rng));
    p.z.push_back(u(rng));
  }
  return p;
}

}  // namespace opd::test
