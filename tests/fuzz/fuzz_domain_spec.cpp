// libFuzzer harness: the domain-spec parser (domain_spec_dimension, parse_domain2/3).
//
// Any text either names a domain or throws std::invalid_argument. A parsed domain must
// be usable: finite positive measure, and the power diagram of a few sites in it must
// partition it (measures summing to the domain's).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "opd/domain_spec.h"
#include "opd/domain.h"
#include "opd/power_diagram.h"

namespace {

[[noreturn]] void fail(const char* what, const std::string& spec) {
  std::fprintf(stderr, "fuzz_domain_spec: %s for \"%s\"\n", what, spec.c_str());
  std::abort();
}

template <int D>
void check_domain(const opd::Domain<D>& domain, const std::string& spec) {
  const double measure = domain.measure();
  if (!(measure > 0) || !std::isfinite(measure)) fail("non-finite or non-positive measure", spec);
  const opd::Box<D>& box = domain.bounding_box();
  // Three sites spread over the bounding box (some may lie outside a disk / ball).
  opd::Points<D> sites(D, 3);
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < D; ++a)
      sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * (0.2 + 0.3 * ((k + a) % 3));
  opd::PowerDiagram<D> diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, opd::DiagramOptions{1});
  if (!(std::abs(diagram.total_measure() - measure) <= 1e-9 * measure))
    fail("cell measures do not sum to the domain's", spec);
}

// Fine disks and balls are legitimately slow to build (quadratic in the face count),
// and far slower under this instrumentation (ball level 2, the default: 3 ms in
// Release, seconds here on a loaded machine). Their parsing is the same as for coarse
// ones, and their cost is bounded by the caps that
// tests/kernel/test_parser_regressions.cpp times. So skip building them: `disk` with
// more than 256 segments, `ball` above level 1 (the default level 2 included).
bool expensive(const std::string& spec) {
  const bool disk = spec.rfind("disk:", 0) == 0, ball = spec.rfind("ball:", 0) == 0;
  if (!disk && !ball) return false;
  const std::size_t commas = std::count(spec.begin(), spec.end(), ',');
  if (ball && commas == 3) return true;  // default level
  if (commas != (disk ? 3u : 4u)) return false;
  const double last = std::strtod(spec.c_str() + spec.rfind(',') + 1, nullptr);
  return !(last <= (disk ? 256 : 1));  // NaN counts as expensive too
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1024) return 0;
  const std::string spec(reinterpret_cast<const char*>(data), size);
  int dimension = 0;
  try {
    dimension = opd::domain_spec_dimension(spec);
  } catch (const std::invalid_argument&) {
    // The parsers must reject it too.
    try {
      (void)opd::parse_domain<2>(spec);
      fail("parse_domain2 accepts a spec domain_spec_dimension rejects", spec);
    } catch (const std::invalid_argument&) {
    }
    try {
      (void)opd::parse_domain<3>(spec);
      fail("parse_domain3 accepts a spec domain_spec_dimension rejects", spec);
    } catch (const std::invalid_argument&) {
    }
    return 0;
  }
  if (dimension != 2 && dimension != 3) fail("dimension neither 2 nor 3", spec);
  if (expensive(spec)) return 0;
  try {
    if (dimension == 2) {
      check_domain<2>(opd::parse_domain<2>(spec), spec);
    } else {
      check_domain<3>(opd::parse_domain<3>(spec), spec);
    }
  } catch (const std::invalid_argument&) {
    // Consistent dimension but bad values (inverted box, zero radius...): fine.
  }
  // The other dimension's parser must reject it.
  try {
    if (dimension == 2) {
      (void)opd::parse_domain<3>(spec);
    } else {
      (void)opd::parse_domain<2>(spec);
    }
    fail("a spec parses in both dimensions", spec);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
