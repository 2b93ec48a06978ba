// Helpers that several suites share, defined once: the suites are compiled as
// a few unity files (tests/CMakeLists.txt), where file-local copies would clash.
#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

#include <doctest/doctest.h>

#include "opd/domain.h"
#include "opd/power_diagram.h"
#include "opd/site_operations.h"
#include "opd/weighted_sites.h"

#if defined(__SANITIZE_ADDRESS__)
#define OPD_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OPD_TEST_SANITIZED 1
#endif
#endif

namespace opd::test {

// Built with AddressSanitizer (make test-sanitize): about 10-20x slower, so the
// heaviest cases run smaller there (each says how).
#ifdef OPD_TEST_SANITIZED
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

inline const double kPi = std::acos(-1.0);

// Tests that compare results across thread counts are skipped without OpenMP
// (every count would run on one thread, and the comparison could not fail).
#ifdef _OPENMP
constexpr bool kOpenMP = true;
#else
constexpr bool kOpenMP = false;
#endif

// The path of a file of tests/data.
inline std::string data(const std::string& name) { return std::string(OPD_TEST_DATA) + "/" + name; }

// Writes `text` to a file of /tmp named after this process and `name`; returns its path.
inline std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/opd_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

// Jittered lattice in [lo, hi]^D with small random weights: generic positions,
// no near-degenerate cells, so finite differences see a smooth energy.
template <int D>
WeightedSites<D> jittered(int per_axis, double lo, double hi, unsigned seed, double weight_scale = 0.1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  int n = 1;
  for (int a = 0; a < D; ++a) n *= per_axis;
  const double h = (hi - lo) / per_axis;
  WeightedSites<D> c{Points<D>(D, n), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) {
    int r = i;
    for (int a = 0; a < D; ++a) {
      c.positions(a, i) = lo + h * (r % per_axis + 0.5 + 0.3 * u(rng));
      r /= per_axis;
    }
    c.weights[i] = weight_scale * h * h * u(rng);
  }
  return c;
}

// Writes `text` to a temporary file `name` (write_temp), runs read(path), and
// checks that it throws std::invalid_argument whose message starts with
// "PATH:LINE:" and contains `what`; removes the file.
template <class Read>
void check_file_error(const std::string& name, const std::string& text, int line, const std::string& what,
                      Read&& read) {
  const std::string path = write_temp(name, text);
  std::string message = "(no error)";
  try {
    read(path);
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  CAPTURE(text);
  CAPTURE(message);
  CHECK(message.rfind(path + ":" + std::to_string(line) + ":", 0) == 0);
  CHECK(message.find(what) != std::string::npos);
  std::remove(path.c_str());
}

// Plain Lloyd iterations on Voronoi cells (sites to their cells' centroids),
// written out independently of the library's Lloyd loops.
template <int D>
Points<D> plain_lloyd(Points<D> x, const Domain<D>& domain, int iterations) {
  PowerDiagram<D> d;
  for (int it = 0; it < iterations; ++it) {
    d.compute(x, Eigen::VectorXd(), domain);
    for (int i = 0; i < x.cols(); ++i) x.col(i) = d.cell(i).centroid;
  }
  return x;
}

// n sites drawn uniformly in `domain` by the mesher's own generator.
template <int D>
Points<D> random_sites(const Domain<D>& domain, int n, unsigned seed) {
  Random random(seed);
  Points<D> x(D, n);
  for (int i = 0; i < n; ++i) x.col(i) = random_point<D>(domain, random);
  return x;
}

}  // namespace opd::test
