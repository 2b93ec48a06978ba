// Helpers shared by the bench targets: the common input family, medians, and
// running one measurement in a child process to read its peak memory.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace opd::bench {

// N uniform random sites in [lo, hi]^d; radii r_i ~ U[0.25 h, 0.5 h] with
// h = (volume / N)^(1/d), weights w_i = r_i^2 (zero when !weighted).
struct SiteSet {
  Eigen::MatrixXd positions;  // d x N
  Eigen::VectorXd weights, radii;
};
SiteSet random_sites(int dim, long n, double lo, double hi, bool weighted, unsigned seed);

double median(std::vector<double> values);

// Runs `work` in a forked child; returns what it wrote through `report` and
// the child's peak resident memory in MiB.
struct ChildResult {
  std::vector<double> values;
  double peak_mib = 0;
  bool ok = false;
};
ChildResult run_in_child(const std::function<std::vector<double>()>& work);

double seconds_since(double start);
double now();
// Process CPU time in seconds (all threads): for one-thread timings on a
// shared host, where the wall clock also counts the time other processes hold the core.
double cpu_now();

}  // namespace opd::bench
