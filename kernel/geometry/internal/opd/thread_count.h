// How many OpenMP threads a per-cell loop over n cells gets.
#pragma once

#include <algorithm>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace opd {

// Cells per thread under which a loop stays on the calling thread by default.
// A thread must get enough work to pay for waking it (and, on a loaded
// machine, for the team's barrier waiting on a descheduled member): a 3D cell
// costs about ten times a 2D one.
template <int D>
constexpr int kCellsPerThread = D == 2 ? 200 : 24;

// `requested` > 0 is taken as given (but never more threads than `chunks`);
// 0 means OpenMP's maximum, limited to one thread per kCellsPerThread<D> cells.
template <int D>
int thread_count(int requested, int n, int chunks) {
#ifdef _OPENMP
  const int wanted = requested > 0 ? requested : std::min(omp_get_max_threads(), std::max(1, n / kCellsPerThread<D>));
  return std::max(1, std::min(wanted, chunks));
#else
  (void)requested, (void)n, (void)chunks;
  return 1;
#endif
}

}  // namespace opd
