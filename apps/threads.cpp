#include "threads.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sched.h>
#include <string>
#include <thread>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace opd::app {
namespace {

// The aggregate "cpu" line of /proc/stat: total and idle (idle + iowait) jiffies.
bool cpu_times(double& total, double& idle) {
  std::ifstream stat("/proc/stat");
  std::string label;
  if (!(stat >> label) || label != "cpu") return false;
  total = idle = 0;
  for (int k = 0; k < 8; ++k) {
    double v;
    if (!(stat >> v)) return false;
    total += v;
    if (k == 3 || k == 4) idle += v;
  }
  return true;
}

int allowed_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

int choose_threads(int requested) {
#ifdef _OPENMP
  if (requested > 0) return requested;
  if (std::getenv("OMP_NUM_THREADS")) return omp_get_max_threads();
  const int allowed = allowed_cores();
  const int online = std::max(1u, std::thread::hardware_concurrency());
  int threads = allowed;
  double t0, i0, t1, i1;
  if (cpu_times(t0, i0)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (cpu_times(t1, i1) && t1 > t0) {
      const double idle_cores = online * (i1 - i0) / (t1 - t0);
      threads = std::clamp(int(std::lround(idle_cores)), 1, allowed);
    }
  }
  omp_set_num_threads(threads);
  return threads;
#else
  (void)requested;
  return 1;
#endif
}

}  // namespace opd::app
