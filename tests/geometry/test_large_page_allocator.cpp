// The large-page allocator's cache of freed blocks (large_page_allocator.h):
// a freed block is handed out again, its tail kept apart, the limit holds,
// release empties it, containers still see initialized elements, and threads
// can allocate and free at once.
#include <doctest/doctest.h>

#include <cstdint>
#include <thread>
#include <vector>

#include "opd/large_page_allocator.h"

using namespace opd;

namespace {
constexpr std::size_t kMiB = std::size_t(1) << 20;

// Restores the process's limit (other suites may run in the same process).
struct CacheLimit {
  std::size_t previous;
  explicit CacheLimit(std::size_t bytes) : previous(set_large_page_cache_limit(bytes)) { release_large_page_cache(); }
  ~CacheLimit() {
    release_large_page_cache();
    set_large_page_cache_limit(previous);
  }
};
}  // namespace

TEST_CASE("large pages: a freed block is reused, within the cache limit") {
  const CacheLimit limit(64 * kMiB);
  CHECK(large_page_cache_bytes() == 0);
  void* p = allocate_large_pages(3 * kMiB);  // rounded up to 4 MiB
  CHECK(reinterpret_cast<std::uintptr_t>(p) % (2 * kMiB) == 0);
  static_cast<char*>(p)[3 * kMiB - 1] = 7;
  free_large_pages(p, 3 * kMiB);
  CHECK(large_page_cache_bytes() == 4 * kMiB);
  void* q = allocate_large_pages(4 * kMiB - 100);
  CHECK(q == p);
  CHECK(large_page_cache_bytes() == 0);
#if defined(__linux__)
  // A smaller request takes the block's head; its tail stays kept, aligned.
  free_large_pages(q, 4 * kMiB);
  void* head = allocate_large_pages(kLargePageBytes);
  CHECK(head == p);
  CHECK(large_page_cache_bytes() == 2 * kMiB);
  void* tail = allocate_large_pages(2 * kMiB);
  CHECK(tail == static_cast<char*>(p) + 2 * kMiB);
  CHECK(large_page_cache_bytes() == 0);
  free_large_pages(head, kLargePageBytes);
  free_large_pages(tail, 2 * kMiB);
  CHECK(large_page_cache_bytes() == 4 * kMiB);
#else
  free_large_pages(q, 4 * kMiB);
#endif
  // Beyond the limit: the oldest kept blocks go first; a block larger than
  // the limit is not kept at all.
  set_large_page_cache_limit(6 * kMiB);
  CHECK(large_page_cache_bytes() <= 6 * kMiB);
  void* a = allocate_large_pages(4 * kMiB);
  void* b = allocate_large_pages(4 * kMiB);
  free_large_pages(a, 4 * kMiB);
  free_large_pages(b, 4 * kMiB);
  CHECK(large_page_cache_bytes() == 4 * kMiB);
  CHECK(allocate_large_pages(4 * kMiB) == b);
  free_large_pages(b, 4 * kMiB);
  void* big = allocate_large_pages(8 * kMiB);
  free_large_pages(big, 8 * kMiB);
  CHECK(large_page_cache_bytes() == 4 * kMiB);
  release_large_page_cache();
  CHECK(large_page_cache_bytes() == 0);
  set_large_page_cache_limit(0);
  free_large_pages(allocate_large_pages(kLargePageBytes), kLargePageBytes);
  CHECK(large_page_cache_bytes() == 0);
}

TEST_CASE("large pages: containers on reused memory see initialized elements") {
  const CacheLimit limit(256 * kMiB);
  const std::size_t n = 3 * kMiB / sizeof(double);
  const double* first = nullptr;
  {
    LargeVector<double> v(n, 1.5);
    first = v.data();
  }
  CHECK(large_page_cache_bytes() >= 3 * kMiB);
  LargeVector<double> w(n);
  CHECK(w.data() == first);  // the same memory, handed out again
  std::size_t zeros = 0;
  for (double x : w) zeros += x == 0.0;
  CHECK(zeros == n);
}

TEST_CASE("large pages: threads allocate and free at once") {
  const CacheLimit limit(32 * kMiB);
  auto churn = [](int seed) {
    for (int k = 0; k < 200; ++k) {
      const std::size_t bytes = kLargePageBytes + std::size_t((seed * 7919 + k * 104729) % 5) * kMiB;
      char* p = static_cast<char*>(allocate_large_pages(bytes));
      p[0] = p[bytes - 1] = char(k);
      free_large_pages(p, bytes);
    }
  };
  std::thread t1(churn, 1), t2(churn, 2);
  churn(3);
  t1.join();
  t2.join();
  CHECK(large_page_cache_bytes() <= 32 * kMiB);
  CHECK(large_page_cache_bytes() > 0);
}
