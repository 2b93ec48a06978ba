#include "bench_common.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <random>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace opd::bench {

SiteSet random_sites(int dim, long n, double lo, double hi, bool weighted, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  SiteSet s{Eigen::MatrixXd(dim, n), Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  const double h = std::pow(std::pow(hi - lo, dim) / n, 1.0 / dim);
  for (long i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) s.positions(a, i) = lo + (hi - lo) * u(rng);
    const double r = h * (0.25 + 0.25 * u(rng));
    if (weighted) {
      s.radii[i] = r;
      s.weights[i] = r * r;
    }
  }
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

ChildResult run_in_child(const std::function<std::vector<double>()>& work) {
  int fds[2];
  ChildResult result;
  if (pipe(fds) != 0) return result;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const std::vector<double> values = work();
    const std::size_t bytes = values.size() * sizeof(double);
    if (write(fds[1], values.data(), bytes) != ssize_t(bytes)) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  double buffer[64];
  ssize_t got = 0, r;
  while ((r = read(fds[0], reinterpret_cast<char*>(buffer) + got, sizeof(buffer) - got)) > 0) got += r;
  close(fds[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  result.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  result.values.assign(buffer, buffer + got / sizeof(double));
  result.peak_mib = usage.ru_maxrss / 1024.0;
  return result;
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double seconds_since(double start) { return now() - start; }
double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace opd::bench
