// The thread count of a run when the user gave none (--threads 0 or absent).
#pragma once

namespace opd::app {

// The threads to use: `requested` if > 0; else, when OMP_NUM_THREADS is set,
// OpenMP's count; else the cores idle right now (measured from /proc/stat
// over 50 ms, at least 1, at most the cores this process may run on). On a
// machine whose cores are busy, threads beyond the idle cores wait for
// time slices at every barrier and make a run slower than one thread.
// Sets OpenMP's default to the result, so the libraries' own per-size caps
// (a few hundred cells per thread) still apply; returns it.
int choose_threads(int requested);

}  // namespace opd::app
