// libFuzzer harness: the sites CSV reader (apps/sites_csv.cpp, compiled in from source).
//
// Any bytes either give a consistent SitesFile or throw std::runtime_error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "scratch_dir.h"
#include "sites_csv.h"

namespace {

[[noreturn]] void fail(const char* what) { opd_fuzz::fail_finding("fuzz_sites_csv", what); }

opd_fuzz::ScratchDir scratch;
const std::string scratch_path = scratch.path("input.csv");
const std::string message_prefix = scratch_path + ":";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratch_path;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail("cannot write the scratch file");
  if (size && std::fwrite(data, 1, size, f) != size) fail("short write");
  std::fclose(f);
  try {
    const opd::app::SitesFile file = opd::app::read_sites_csv(path);
    if (file.dim != 2 && file.dim != 3) fail("dimension neither 2 nor 3");
    if (file.positions.rows() != file.dim || file.positions.cols() < 1) fail("bad positions shape");
    if (file.weights.size() != file.positions.cols()) fail("weights and positions disagree");
    if (!file.positions.allFinite() || !file.weights.allFinite()) fail("non-finite value accepted");
    if (!file.has_weights && file.weights.cwiseAbs().maxCoeff() != 0) fail("weights without a w column");
  } catch (const std::runtime_error& e) {
    // Messages are FILE:LINE: what, or "cannot read".
    const std::string what = e.what();
    if (!opd_fuzz::starts_with_untraced(what.c_str(), message_prefix) && what.rfind("cannot read", 0) != 0) fail("message without FILE:LINE");
  }
  return 0;
}
