// A harness's private scratch directory (the readers take paths, so each input is
// written to a file first), removed with its files at exit, and the check that an
// error message begins with a scratch file's name.
//
// The directory's name is new in every run (mkdtemp). libFuzzer adds the operands
// of traced comparisons to its mutation dictionary, so comparing messages with that
// name in instrumented code made one -seed search differently from run to run (CI
// met a finding the same command had not met here). The check is therefore compiled
// without coverage and never inlined into instrumented code.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

namespace opd_fuzz {

// A harness's finding: the message on stderr, then abort (libFuzzer records the input).
[[noreturn]] inline void fail_finding(const char* harness, const char* what) {
  std::fprintf(stderr, "%s: %s\n", harness, what);
  std::abort();
}

class ScratchDir {
 public:
  ScratchDir() {
    char name[] = "/tmp/opd-fuzz-XXXXXX";
    if (!mkdtemp(name)) {
      std::perror("opd fuzz harness: mkdtemp");
      std::abort();
    }
    dir_ = name;
  }
  ~ScratchDir() {
    for (const std::string& f : files_) std::remove(f.c_str());
    rmdir(dir_.c_str());
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  // The path of `name` inside the directory (removed at exit). Called once per
  // name, at start-up: the set's string comparisons would be traced.
  std::string path(const std::string& name) { return *files_.insert(dir_ + "/" + name).first; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::set<std::string> files_;
};

// Whether `text` begins with `prefix`, invisible to libFuzzer's comparison tracing.
__attribute__((noinline, no_sanitize("coverage"))) inline bool starts_with_untraced(const char* text,
                                                                                   const std::string& prefix) {
  const char* p = prefix.c_str();
  while (*p && *text == *p) ++text, ++p;
  return *p == '\0';
}

}  // namespace opd_fuzz
