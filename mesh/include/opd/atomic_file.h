// Output files appear whole or not at all: write to a temporary name beside
// the target (PATH.tmp.PID), then rename over it. Not thread safe (one writer
// per object; distinct objects may write on distinct threads); two processes
// writing one path leave one whole file.
#pragma once

#include <fstream>
#include <memory>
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

  // Removes the temporaries of every AtomicFile of the process not yet
  // committed. Async-signal-safe (unlink only, no allocation, no lock): for a
  // signal handler about to _exit, so that no PATH.tmp.PID stays behind.
  // At most kTracked files open at once are tracked (more are written as
  // usual, untracked).
  static void remove_temporaries_now();
  static constexpr int kTracked = 64;

 private:
  std::string path_, temporary_;
  std::unique_ptr<char[]> buffer_;  // the stream's (larger than the default: fewer writes)
  std::ofstream out_;
  int slot_ = -1;  // in the table remove_temporaries_now reads, or -1
  bool committed_ = false;
};

}  // namespace opd
