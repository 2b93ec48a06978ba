#include "opd/large_page_allocator.h"

#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace opd {
namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
std::size_t round_up(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
}  // namespace

#if defined(__linux__)
void* allocate_large_pages(std::size_t bytes) {
  const std::size_t size = round_up(bytes);
  if (size < bytes) throw std::bad_alloc();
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

void free_large_pages(void* pointer, std::size_t bytes) noexcept {
  if (pointer) munmap(pointer, round_up(bytes));
}
#else
void* allocate_large_pages(std::size_t bytes) {
  return ::operator new(bytes, std::align_val_t(kHugePage));
}

void free_large_pages(void* pointer, std::size_t) noexcept {
  ::operator delete(pointer, std::align_val_t(kHugePage));
}
#endif

}  // namespace opd
