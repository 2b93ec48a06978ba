// OPD_TARGET_CLONES before a function definition: GCC compiles it three
// times, for the baseline x86-64 (SSE2, 2 doubles per vector), AVX2 (4) and
// AVX-512 (8), and the loader picks the widest copy the CPU runs (an ifunc).
// Only for loops whose every result is computed element by element: without
// FMA (the kernel libraries build with -ffp-contract=off, and neither target
// enables it) each operation rounds as in SSE2, so every copy gives the same
// bits. Not for reductions (`omp simd reduction` sums in as many partial sums
// as there are lanes), and not for loops of a few iterations (an ifunc call
// cannot be inlined). Elsewhere (other compilers, other CPUs, or with
// OPD_NO_TARGET_CLONES defined) the macro is empty.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(OPD_NO_TARGET_CLONES)
#define OPD_TARGET_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define OPD_TARGET_CLONES
#endif
