#include "opd/large_page_allocator.h"

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace opd {
namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
std::size_t round_up(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

#if defined(__linux__)
void* map_aligned(std::size_t size) {
  // Map one huge page more than needed, then unmap the unaligned ends.
  void* raw = mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (start + kHugePage - 1) / kHugePage * kHugePage;
  const std::size_t head = aligned - start;
  if (head > 0) munmap(raw, head);
  if (kHugePage - head > 0) munmap(reinterpret_cast<void*>(aligned + size), kHugePage - head);
  void* pointer = reinterpret_cast<void*>(aligned);
  madvise(pointer, size, MADV_HUGEPAGE);  // advice: ordinary pages if refused
  return pointer;
}
void unmap(void* pointer, std::size_t size) noexcept { munmap(pointer, size); }
constexpr bool kSplit = true;  // a mapped block's 2 MiB-aligned tail can be kept and unmapped apart
std::size_t default_limit() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? std::size_t(pages) / 8 * std::size_t(page) : std::size_t(1) << 30;
}
#else
void* map_aligned(std::size_t size) { return ::operator new(size, std::align_val_t(kHugePage)); }
void unmap(void* pointer, std::size_t) noexcept { ::operator delete(pointer, std::align_val_t(kHugePage)); }
constexpr bool kSplit = false;  // operator delete frees whole blocks only: reuse blocks of the same size
std::size_t default_limit() { return std::size_t(1) << 30; }
#endif

// Freed blocks (2 MiB aligned, sizes multiples of 2 MiB), oldest first.
struct Block {
  void* pointer;
  std::size_t size;
};
struct Cache {
  std::mutex mutex;
  std::vector<Block> blocks;
  std::size_t bytes = 0;
  std::size_t limit = default_limit();

  // Unmaps the oldest blocks until at most `keep` bytes are kept (mutex held).
  void trim(std::size_t keep) noexcept {
    std::size_t k = 0;
    for (; k < blocks.size() && bytes > keep; ++k) {
      unmap(blocks[k].pointer, blocks[k].size);
      bytes -= blocks[k].size;
    }
    blocks.erase(blocks.begin(), blocks.begin() + k);
  }
};
// Never destroyed: containers with static storage may free blocks at exit.
Cache& cache() {
  static Cache* const instance = new Cache;
  return *instance;
}
}  // namespace

void* allocate_large_pages(std::size_t bytes) {
  const std::size_t size = round_up(bytes);
  if (size < bytes) throw std::bad_alloc();
  Cache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    // The smallest kept block that is large enough; its tail beyond `size`
    // stays kept as a block of its own (a multiple of 2 MiB, still aligned).
    std::size_t best = c.blocks.size();
    for (std::size_t k = 0; k < c.blocks.size(); ++k) {
      const std::size_t have = c.blocks[k].size;
      if ((kSplit ? have >= size : have == size) && (best == c.blocks.size() || have < c.blocks[best].size)) best = k;
    }
    if (best < c.blocks.size()) {
      Block& block = c.blocks[best];
      void* const pointer = block.pointer;
      c.bytes -= size;
      if (block.size > size) {
        block = {static_cast<char*>(pointer) + size, block.size - size};
      } else {
        c.blocks.erase(c.blocks.begin() + best);
      }
      return pointer;
    }
  }
  return map_aligned(size);
}

void free_large_pages(void* pointer, std::size_t bytes) noexcept {
  if (!pointer) return;
  const std::size_t size = round_up(bytes);
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  if (size > c.limit) {
    unmap(pointer, size);
    return;
  }
  c.trim(c.limit - size);
  try {
    c.blocks.push_back({pointer, size});
    c.bytes += size;
  } catch (...) {  // no memory for the record: give the block back instead
    unmap(pointer, size);
  }
}

std::size_t set_large_page_cache_limit(std::size_t bytes) noexcept {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  const std::size_t previous = c.limit;
  c.limit = bytes;
  c.trim(bytes);
  return previous;
}

std::size_t large_page_cache_limit() noexcept {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.limit;
}

std::size_t large_page_cache_bytes() noexcept {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.bytes;
}

void release_large_page_cache() noexcept {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.trim(0);
}

}  // namespace opd
