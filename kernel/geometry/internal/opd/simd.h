// Vectorized loops over samples.
#pragma once

// OPD_SIMD(reduction(+ : a, b)) before a loop over samples: `omp simd` lets
// the compiler vectorize it, reordering the reductions (results stay
// deterministic: the order is fixed at compile time, whatever the threads).
// Without OpenMP the loop stays a plain loop.
#ifdef _OPENMP
#define OPD_STRINGIFY(...) #__VA_ARGS__
#define OPD_SIMD(...) _Pragma(OPD_STRINGIFY(omp simd __VA_ARGS__))
#else
#define OPD_SIMD(...)
#endif
