#include "opd/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <unistd.h>

namespace opd {
namespace {

constexpr std::size_t kBuffer = 1 << 20;

// The temporaries being written: a slot is free (0), being filled (1), holds
// a path (2) or is being removed by remove_temporaries_now (3). Lock-free
// atomics only, so that a signal handler may read it at any moment.
struct Slot {
  std::atomic<int> state{0};
  char path[PATH_MAX];
};
Slot g_slots[AtomicFile::kTracked];
static_assert(std::atomic<int>::is_always_lock_free, "signal-safe slots need lock-free atomics");

int track(const std::string& path) {
  if (path.size() >= PATH_MAX) return -1;
  for (int k = 0; k < AtomicFile::kTracked; ++k) {
    int expected = 0;
    if (!g_slots[k].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_slots[k].path, path.c_str(), path.size() + 1);
    g_slots[k].state.store(2);
    return k;
  }
  return -1;
}

void untrack(int slot) {
  if (slot < 0) return;
  int expected = 2;
  // State 3: a handler is removing it and the process is about to end: leave it.
  g_slots[slot].state.compare_exchange_strong(expected, 0);
}

}  // namespace

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temporary_(path_ + ".tmp." + std::to_string(::getpid())),
      buffer_(new char[kBuffer]) {
  out_.rdbuf()->pubsetbuf(buffer_.get(), kBuffer);
  slot_ = track(temporary_);
  out_.open(temporary_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    const int error = errno;
    untrack(slot_);
    throw std::runtime_error("cannot write \"" + path_ + "\": " + std::strerror(error));
  }
  out_.precision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::remove(temporary_.c_str());
    untrack(slot_);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw std::runtime_error("error while writing \"" + path_ + "\"");
  out_.close();
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0)
    throw std::runtime_error("cannot rename into \"" + path_ + "\": " + std::strerror(errno));
  untrack(slot_);
  committed_ = true;
}

void AtomicFile::remove_temporaries_now() {
  for (Slot& s : g_slots) {
    int expected = 2;
    if (s.state.compare_exchange_strong(expected, 3)) ::unlink(s.path);
  }
}

}  // namespace opd
