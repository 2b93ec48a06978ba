// Output files appear whole or not at all: write to a temporary name beside
// the target (PATH.tmp.PID), then rename over it. Not thread safe (one writer
// per object); two processes writing one path leave one whole file.
#pragma once

#include <fstream>
#include <string>

namespace opd {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // throws std::runtime_error if it cannot be created
  ~AtomicFile();                          // removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  void commit();  // flushes, checks for write errors, renames into place

 private:
  std::string path_, temporary_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace opd
