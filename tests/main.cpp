#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

// Read by LeakSanitizer when the suite is built with sanitizers (and unused
// otherwise). clang's OpenMP runtime keeps per-thread state for std::threads that
// called into OpenMP and never frees it: not a leak of ours (the FormulaField
// concurrency test starts such threads).
extern "C" const char* __lsan_default_suppressions() { return "leak:libomp.so\n"; }
