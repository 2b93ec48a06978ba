// The threads of concurrent Monte-Carlo trials (mesher_driver.cpp): a race in
// lockstep that stops a trial once another has stopped lower, and the
// sharing of a run's threads among the trials still working. Results never
// depend on any of this, only the time.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace opd {
namespace trial_threads {


// Concurrent MCM trials in lockstep (see Mesher::search_trials): before its
// evaluation k + 1 a trial publishes that it goes past k, waits until every
// other trial has gone past k or stopped, and is stopped if one that stopped
// within k evaluations has a lower energy than its best.
class Race {
 public:
  explicit Race(int count) : past_(count), stopped_(count), energy_(count) {
    for (int t = 0; t < count; ++t) {
      past_[t].store(-1);
      stopped_[t].store(-1);
    }
  }
  bool proceed(int t, int k, double best) {
    past_[t].store(k, std::memory_order_release);
    double lowest = std::numeric_limits<double>::infinity();
    for (int u = 0; u < int(past_.size()); ++u) {
      if (u == t) continue;
      int stop;
      while ((stop = stopped_[u].load(std::memory_order_acquire)) < 0 && past_[u].load(std::memory_order_acquire) < k)
        std::this_thread::yield();
      if (stop >= 0 && stop <= k) lowest = std::min(lowest, energy_[u]);
    }
    return !(best > lowest);
  }
  void finish(int t, int evaluations, double energy) {
    energy_[t] = energy;
    stopped_[t].store(evaluations, std::memory_order_release);
  }

 private:
  std::vector<std::atomic<int>> past_, stopped_;
  std::vector<double> energy_;  // written before stopped_ is published
};

// Tells the race that trial t stopped, whatever ends its search (an exception
// too: the others would wait for it forever). At namespace scope because clang
// 14 rejects a local class's destructor inside an OpenMP loop of a template.
struct RaceFinish {
  Race& race;
  int t;
  bool publish;
  LocalSearchResult result;
  ~RaceFinish() {
    if (publish) race.finish(t, result.evaluations, result.energy);
  }
};

// False under OMP_WAIT_POLICY=active: a thread waiting at a barrier then
// spins instead of sleeping, and keeps its core.
inline bool waiting_threads_sleep() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  if (!policy) return true;
  std::string value(policy);
  for (char& c : value) c = char(std::tolower(static_cast<unsigned char>(c)));
  return value != "active";
}

// The threads of concurrent trials, shared among those still working: one
// that finished hands its threads to the others. Results do not depend on
// thread counts, so this changes only the time. Not while finished trials'
// threads spin (waiting_threads_sleep): a lent thread would share a core with
// one, and Fig. 8 took 1.6-1.7x the time.
class SharedThreads {
 public:
  SharedThreads(int total, int each, int working)
      : total_(waiting_threads_sleep() ? total : each), each_(each), working_(working) {}
  int share() const { return std::max(each_, total_ / std::max(1, working_.load(std::memory_order_relaxed))); }
  std::function<int()> budget() const {
    return [this] { return share(); };
  }
  void done() { working_.fetch_sub(1, std::memory_order_relaxed); }

 private:
  const int total_, each_;
  std::atomic<int> working_;
};

// Lets parallel regions inside a parallel region run on a team of their own
// while it lives (OpenMP's default runs them on the calling thread alone).
// The setting is process-wide: meshes run at once from several threads of a
// caller may restore it early, which costs time only.
struct NestedParallelism {
#ifdef _OPENMP
  const int levels = omp_get_max_active_levels();
  NestedParallelism() {
    if (levels < 2) omp_set_max_active_levels(2);
  }
  ~NestedParallelism() {
    if (levels < 2) omp_set_max_active_levels(levels);
  }
#endif
};

// The threads a run may use: `requested`, or all of OpenMP's (0).
inline int total_threads(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  return requested > 0 ? requested : 1;
#endif
}

}  // namespace trial_threads
}  // namespace opd
