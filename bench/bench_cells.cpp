// bench_cells: power-diagram construction speed on the common input family
// (N uniform random sites in [0,1]^d, weights r^2 with r ~ U[0.25h, 0.5h]).
// Prints cells/s (median over runs), peak memory and the sum of measures; in
// 3D, when the Debian `voro++` command is installed, times it on the same
// weighted points (radical tessellation) and prints our speed over its speed.
//
// usage: bench_cells [--quick] [--runs R] [--max-n N]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "bench_common.h"
#include "opd/power_diagram.h"

using namespace opd;
using namespace opd::bench;

namespace {

template <int D>
std::vector<double> measure_opd(long n, bool weighted, int threads, int runs) {
  const SiteSet s = random_sites(D, n, 0, 1, weighted, 12345);
  const Points<D> sites = s.positions;
  const Domain<D> domain = Domain<D>::box(Vec<D>::Zero(), Vec<D>::Ones());
  PowerDiagram<D> diagram;
  std::vector<double> rates;
  for (int r = 0; r < runs; ++r) {
    // A fresh diagram each run: a reused one would start 2D cells from the
    // previous run's neighbours (power_diagram.h), the same sites' best case.
    diagram = PowerDiagram<D>();
    const double start = now();
    diagram.compute(sites, s.weights, domain, DiagramOptions{threads, 2.0});
    rates.push_back(n / seconds_since(start));
  }
  return {median(rates), diagram.total_measure(), double(diagram.n_empty())};
}

bool have_voro() { return std::system("command -v voro++ > /dev/null 2>&1") == 0; }

// voro++ radical tessellation of the same weighted 3D points; returns cells/s
// (median) and the sum of its volumes, read back from its output.
std::vector<double> measure_voro(long n, int runs) {
  const SiteSet s = random_sites(3, n, 0, 1, true, 12345);
  const std::string base = "/tmp/opd_bench_voro_" + std::to_string(n);
  {
    std::ofstream out(base);
    out.precision(17);
    for (long i = 0; i < n; ++i)
      out << i << ' ' << s.positions(0, i) << ' ' << s.positions(1, i) << ' ' << s.positions(2, i)
          << ' ' << s.radii[i] << '\n';
  }
  std::vector<double> rates;
  const std::string command = "voro++ -r -c '%v' 0 1 0 1 0 1 " + base;
  for (int r = 0; r < runs; ++r) {
    const double start = now();
    if (std::system(command.c_str()) != 0) return {};
    rates.push_back(n / seconds_since(start));
  }
  double total = 0, v;
  std::ifstream in(base + ".vol");
  while (in >> v) total += v;
  std::remove(base.c_str());
  std::remove((base + ".vol").c_str());
  return {median(rates), total};
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  long max_n = 1000000;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick")) max_n = 100000, runs = 3;
    else if (!std::strcmp(argv[k], "--runs") && k + 1 < argc) runs = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--max-n") && k + 1 < argc) max_n = std::atol(argv[++k]);
    else {
      std::fprintf(stderr, "usage: bench_cells [--quick] [--runs R] [--max-n N]\n");
      return 2;
    }
  }
  const bool voro = have_voro();
  std::printf("| d | N | weights | threads | cells/s (median of %d) | per thread | peak MiB | sum of measures | empty | vs voro++ |\n", runs);
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int dim : {2, 3})
    for (long n = 10000; n <= max_n; n *= 10)
      for (bool weighted : {true, false}) {
        double voro_rate = 0;
        if (dim == 3 && weighted && voro) {
          const std::vector<double> v = measure_voro(n, std::min(runs, 3));
          if (v.size() == 2) {
            voro_rate = v[0];
            std::printf("| 3 | %ld | r^2 | voro++ 1 | %.3g | %.3g | | %.15g | | 1 |\n", n, v[0], v[0], v[1]);
          }
        }
        for (int threads : {1, 2}) {
          const ChildResult r = run_in_child([&] {
            return dim == 2 ? measure_opd<2>(n, weighted, threads, runs)
                            : measure_opd<3>(n, weighted, threads, runs);
          });
          if (!r.ok || r.values.size() != 3) {
            std::printf("| %d | %ld | %s | %d | failed | | | | | |\n", dim, n, weighted ? "r^2" : "0", threads);
            continue;
          }
          char ratio[32] = "";
          if (voro_rate > 0 && weighted) std::snprintf(ratio, sizeof ratio, "%.2f", r.values[0] / voro_rate);
          std::printf("| %d | %ld | %s | %d | %.3g | %.3g | %.0f | %.15g | %.0f | %s |\n", dim, n,
                      weighted ? "r^2" : "0", threads, r.values[0], r.values[0] / threads, r.peak_mib,
                      r.values[1], r.values[2], ratio);
          std::fflush(stdout);
        }
      }
  if (!voro) std::printf("\n(voro++ not installed: `apt-get install voro++` to compare)\n");
  return 0;
}
