// libFuzzer harness: the polygon file reader (polygon_reader.h), through
// polygon_file_domain (read, check, triangulate, merge into convex pieces).
//
// Any bytes either give a domain or throw std::invalid_argument naming FILE:LINE
// (or FILE). A domain must have a positive finite measure and be partitioned by the
// power diagram of a few sites.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "opd/polygon_reader.h"
#include "opd/power_diagram.h"
#include "scratch_dir.h"

namespace {

[[noreturn]] void fail(const char* what) { opd_fuzz::fail_finding("fuzz_polygon_reader", what); }

opd_fuzz::ScratchDir scratch;
const std::string scratch_path = scratch.path("input.polygon");

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // triangulation is quadratic; long inputs only slow the search
  const std::string& path = scratch_path;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail("cannot write the scratch file");
  if (size && std::fwrite(data, 1, size, f) != size) fail("short write");
  std::fclose(f);
  opd::Domain2 domain;
  try {
    domain = opd::polygon_file_domain(path);
  } catch (const std::invalid_argument& e) {
    if (!opd_fuzz::starts_with_untraced(e.what(), path)) fail("message without the file name");
    return 0;
  }
  const double measure = domain.measure();
  if (!(measure > 0) || !std::isfinite(measure)) fail("non-finite or non-positive measure");
  const opd::Box<2>& box = domain.bounding_box();
  opd::Points<2> sites(2, 3);
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 2; ++a) sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * (0.2 + 0.3 * ((k + a) % 3));
  opd::PowerDiagram2 diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, opd::DiagramOptions{1});
  if (!(std::abs(diagram.total_measure() - measure) <= 1e-9 * measure)) fail("cell measures do not sum to the domain's");
  return 0;
}
