// A hint that memory will soon be written: the cache line is fetched
// while other work goes on. For arrays indexed by site id, which an input in
// no spatial order makes random (docs/kernel.md "Fifth round"). No-ops where
// the compiler has no prefetch builtin; never change a result.
#pragma once

namespace opd {

inline void prefetch_for_write(const void* address) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(address, 1);
#else
  (void)address;
#endif
}

}  // namespace opd
