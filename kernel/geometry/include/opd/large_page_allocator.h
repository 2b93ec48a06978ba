// An allocator for the arrays whose size grows with the number of sites.
//
// A fresh array is paid for page by page when it is first written (a minor
// page fault per 4 KiB); on a virtual machine each fault costs microseconds,
// a large part of building a fresh diagram (docs/kernel.md). Blocks of at
// least kLargePageBytes are therefore mapped on their own, aligned to 2 MiB
// and advised as transparent huge pages (Linux madvise(MADV_HUGEPAGE); where
// the system refuses, or on other systems, they are ordinary pages). Smaller
// blocks come from operator new. A mapped block is rounded up to a multiple
// of 2 MiB: that much is resident once it is touched where huge pages are
// granted (a 300 KiB array then holds 2 MiB of memory).
//
// Freed blocks are kept for reuse, like a heap keeps freed memory: a new
// diagram then writes memory that is already resident instead of faulting in
// fresh pages (a virtual machine that hands freed memory back to its host
// pays the host's faults again on every fresh 1e6-site diagram: docs/kernel.md).
// At most large_page_cache_limit() bytes are kept (default: an eighth of the
// physical memory), so a process may stay up to that much above its live
// arrays; release_large_page_cache() unmaps them. Reused memory holds old
// contents (containers initialize what they construct).
//
// Stateless: any two instances compare equal, so containers using it copy,
// move and swap like std::allocator's. Thread-safe as operator new is.
// allocate throws std::bad_alloc when the memory cannot be mapped.
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace opd {

constexpr std::size_t kLargePageBytes = std::size_t(1) << 18;

void* allocate_large_pages(std::size_t bytes);               // bytes >= kLargePageBytes
void free_large_pages(void* pointer, std::size_t bytes) noexcept;  // the same bytes

// The most bytes of freed blocks kept for reuse; setting it unmaps kept
// blocks beyond the new limit (0: keep none). Returns the previous limit.
std::size_t set_large_page_cache_limit(std::size_t bytes) noexcept;
std::size_t large_page_cache_limit() noexcept;
std::size_t large_page_cache_bytes() noexcept;  // bytes kept now
void release_large_page_cache() noexcept;       // unmaps every kept block

template <class T>
struct LargePageAllocator {
  using value_type = T;
  LargePageAllocator() noexcept = default;
  template <class U>
  LargePageAllocator(const LargePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= kLargePageBytes) return static_cast<T*>(allocate_large_pages(bytes));
    if constexpr (alignof(T) > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
      return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
    else
      return static_cast<T*>(::operator new(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= kLargePageBytes) free_large_pages(p, bytes);
    else if constexpr (alignof(T) > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
      ::operator delete(p, std::align_val_t(alignof(T)));
    else
      ::operator delete(p);
  }
  template <class U>
  bool operator==(const LargePageAllocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const LargePageAllocator<U>&) const noexcept { return false; }
};

// A std::vector whose large buffers live in huge pages.
template <class T>
using LargeVector = std::vector<T, LargePageAllocator<T>>;

// The same, except that resize() default-initializes the elements it adds
// (trivial types are left as the memory was, not zeroed): for arrays whose
// every element is written before it is read, where zeroing would be a
// serial pass over fresh memory.
template <class T>
struct DefaultInitLargePageAllocator : LargePageAllocator<T> {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = DefaultInitLargePageAllocator<U>;
  };
  DefaultInitLargePageAllocator() noexcept = default;
  template <class U>
  DefaultInitLargePageAllocator(const DefaultInitLargePageAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using UninitializedLargeVector = std::vector<T, DefaultInitLargePageAllocator<T>>;

}  // namespace opd
