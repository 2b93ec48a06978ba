// libFuzzer harness: the sites CSV reader (apps/sites_csv.cpp, compiled in from source).
//
// The reader takes a path, so each input is written to a private temporary file first.
// Any bytes either give a consistent SitesFile or throw std::runtime_error.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sites_csv.h"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_sites_csv: %s\n", what);
  std::abort();
}

// The scratch file, removed at exit. One object owns both the name and the removal,
// so the name cannot be destroyed before the removal uses it.
struct ScratchFile {
  std::string path;
  ScratchFile() {
    char name[] = "/tmp/opd-fuzz-sites-XXXXXX";
    const int fd = mkstemp(name);
    if (fd < 0) fail("mkstemp failed");
    close(fd);
    path = name;
  }
  ~ScratchFile() { std::remove(path.c_str()); }
} scratch;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratch.path;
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
    if (what.rfind(path + ":", 0) != 0 && what.rfind("cannot read", 0) != 0) fail("message without FILE:LINE");
  }
  return 0;
}
