// bench_cells: power-diagram construction speed on the common input family
// (N uniform random sites in [0,1]^d, weights r^2 with r ~ U[0.25h, 0.5h]).
// Prints cells/s (median over runs), peak memory and the sum of measures; in
// 3D, when the Debian `voro++` command is installed, times it on the same
// weighted points (radical tessellation) and prints our speed over its speed.
//
// Then the inputs where the old security radius was quadratic (2D, 20,000
// sites, 1 thread, CPU seconds per diagram): sites far from their cells (the
// squashed generators of a 10:1 stretched random diagram on [-1,1]^2, as an
// anisotropic `opd mesh` result: sites within |y| < 0.01, cells spanning
// [-1,1]; and, with --sites FILE, an x,y,w file such as `opd mesh`'s
// sites.csv, domain [-1,1]^2), and weights spread over 1e6 h^2, each with the
// ratio to 20,000 uniform unweighted sites in the same run; and the squashed
// generators in 3D (10:1:1 cells on [-1,1]^3) against 20,000 uniform 3D sites;
// clustered sites (90% in a small ball), graded ones (a density peaked
// as |x - c|^-1.5) and samples of an ellipse / ellipsoid, 2D and 3D, against
// uniform ones.
//
// usage: bench_cells [--quick] [--runs R] [--max-n N] [--sites FILE] [--far-only]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <type_traits>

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
    diagram.compute(sites, s.weights, domain, DiagramOptions{threads});
    rates.push_back(n / seconds_since(start));
  }
  return {median(rates), diagram.total_measure(), double(diagram.n_empty())};
}

// CPU seconds per diagram (median of `runs`, 1 thread, a fresh diagram each
// run; CPU time, not wall: the host is shared).
template <int D>
double time_diagram(const Points<D>& sites, const Eigen::VectorXd& weights, const Domain<D>& domain, int runs,
                    double* total = nullptr) {
  std::vector<double> seconds;
  PowerDiagram<D> diagram;
  for (int r = 0; r < runs; ++r) {
    diagram = PowerDiagram<D>();
    const double start = cpu_now();
    diagram.compute(sites, weights, domain, DiagramOptions{1});
    seconds.push_back(cpu_now() - start);
  }
  if (total) *total = diagram.total_measure();
  return median(seconds);
}

// x,y,w rows after a header line; empty on any problem.
bool read_sites(const std::string& path, Points<2>& sites, Eigen::VectorXd& weights) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return false;
  std::vector<double> v;
  double x, y, w;
  char c1, c2;
  while (in >> x >> c1 >> y >> c2 >> w) v.insert(v.end(), {x, y, w});
  const long n = long(v.size() / 3);
  if (n == 0) return false;
  sites.resize(2, n);
  weights.resize(n);
  for (long i = 0; i < n; ++i) sites(0, i) = v[3 * i], sites(1, i) = v[3 * i + 1], weights[i] = v[3 * i + 2];
  return true;
}

void far_and_spread(int runs, const std::string& sites_file) {
  const long n = 20000;
  const Domain<2> square = Domain<2>::box(Vec2(-1, -1), Vec2(1, 1));
  const SiteSet uniform = random_sites(2, n, -1, 1, false, 777);
  const Points<2> base = uniform.positions;
  double total = 0;
  const double reference = time_diagram<2>(base, Eigen::VectorXd(), square, runs, &total);
  std::printf("\n| input (2D unless 3D), N = %ld, 1 thread | CPU seconds (median of %d) | vs uniform | sum of measures |\n", n, runs);
  std::printf("|---|---|---|---|\n");
  std::printf("| uniform, unweighted | %.4f | 1 | %.15g |\n", reference, total);
  // Squashed generators: p uniform in A^-1 [-1,1]^2, A = diag(1, 10); the
  // cells A(Vor(p)) are the power cells of x = A^-T p, w = |x|^2 - |p|^2.
  {
    Points<2> x(2, n);
    Eigen::VectorXd w(n);
    for (long i = 0; i < n; ++i) {
      const Vec2 p(base(0, i), base(1, i) / 10);
      x.col(i) = Vec2(p.x(), p.y() / 10);
      w[i] = x.col(i).squaredNorm() - p.squaredNorm();
    }
    const double t = time_diagram<2>(x, w, square, runs, &total);
    std::printf("| squashed generators of a 10:1 stretched diagram (|y| < 0.01) | %.4f | %.2f | %.15g |\n", t,
                t / reference, total);
  }
  if (!sites_file.empty()) {
    Points<2> x;
    Eigen::VectorXd w;
    if (!read_sites(sites_file, x, w)) {
      std::printf("| %s: not an x,y,w file | | | |\n", sites_file.c_str());
    } else {
      const SiteSet u = random_sites(2, x.cols(), -1, 1, false, 778);
      const Points<2> ux = u.positions;
      const double ref = time_diagram<2>(ux, Eigen::VectorXd(), square, runs);
      const double t = time_diagram<2>(x, w, square, runs, &total);
      std::printf("| %s (%ld sites; uniform: %.4f s) | %.4f | %.2f | %.15g |\n", sites_file.c_str(), long(x.cols()),
                  ref, t, t / ref, total);
    }
  }
  // 3D: the same construction with A = diag(1, 1, 10) on [-1,1]^3.
  {
    const SiteSet u3 = random_sites(3, n, -1, 1, false, 780);
    const Domain<3> cube = Domain<3>::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
    Points<3> x(3, n);
    Eigen::VectorXd w(n);
    for (long i = 0; i < n; ++i) {
      const Vec3 p(u3.positions(0, i), u3.positions(1, i), u3.positions(2, i) / 10);
      x.col(i) = Vec3(p.x(), p.y(), p.z() / 10);
      w[i] = x.col(i).squaredNorm() - p.squaredNorm();
    }
    const Points<3> ux = u3.positions;
    double total3 = 0;
    const double ref = time_diagram<3>(ux, Eigen::VectorXd(), cube, runs);
    const double t = time_diagram<3>(x, w, cube, runs, &total3);
    std::printf("| 3D: squashed generators of a 10:1 stretched diagram (|z| < 0.01; uniform: %.4f s) | %.4f | %.2f | %.15g |\n",
                ref, t, t / ref, total3);
  }
  // Clustered sites (a density with a sharp peak, as an adaptive mesh has):
  // 90% uniform in a small ball (radius 0.02 of the half-side: 1e-3 of the
  // box's volume in 3D, 3e-4 of its area in 2D), the rest uniform in the box;
  // graded ones, whose density grows as |x - c|^-1.5 towards a centre c (at
  // distance r = u^p from it, u uniform, p = D / (D - 1.5)); and samples of
  // an ellipse (ellipsoid) centred in the box, as of a shape's boundary.
  {
    std::mt19937_64 crng(781);
    std::uniform_real_distribution<double> c(-1, 1);
    std::normal_distribution<double> g(0, 1);
    enum Kind { kClustered, kGraded, kCurve };
    const auto peaked = [&](auto dimension, Kind kind) {
      constexpr int D = decltype(dimension)::value;
      const bool graded = kind == kGraded;
      Points<D> x(D, n);
      for (long i = 0; i < n; ++i) {
        Vec<D> q;
        for (int a = 0; a < D; ++a) q[a] = c(crng);
        if (kind == kCurve) {
          for (int a = 0; a < D; ++a) q[a] = g(crng);
          q.normalize();
          for (int a = 0; a < D; ++a) q[a] *= 0.8 - 0.2 * a;
        } else if (graded) {
          for (int a = 0; a < D; ++a) q[a] = g(crng);
          q = Vec<D>::Constant(0.3) + 0.6 * std::pow(0.5 * (c(crng) + 1), D / (D - 1.5)) * q.normalized();
        } else if (i % 10 != 0) {
          while (q.norm() > 1)
            for (int a = 0; a < D; ++a) q[a] = c(crng);
          q = Vec<D>::Constant(0.3) + 0.02 * q;
        }
        x.col(i) = q;
      }
      const Domain<D> box = Domain<D>::box(Vec<D>::Constant(-1), Vec<D>::Constant(1));
      const SiteSet u = random_sites(D, n, -1, 1, false, 782);
      const Points<D> ux = u.positions;
      double sum = 0;
      const double ref = time_diagram<D>(ux, Eigen::VectorXd(), box, runs);
      const double t = time_diagram<D>(x, Eigen::VectorXd(), box, runs, &sum);
      std::printf("| %s%s (uniform: %.4f s) | %.4f | %.2f | %.15g |\n", D == 3 ? "3D: " : "",
                  kind == kCurve ? (D == 2 ? "samples of an ellipse (axes 0.8, 0.6)" : "samples of an ellipsoid (axes 0.8, 0.6, 0.4)")
                  : graded       ? "graded: density |x - c|^-1.5 in a ball of radius 0.6"
                                 : "90% of the sites in a ball of radius 0.02",
                  ref, t, t / ref, sum);
    };
    for (Kind kind : {kClustered, kGraded, kCurve}) {
      peaked(std::integral_constant<int, 2>(), kind);
      peaked(std::integral_constant<int, 3>(), kind);
    }
  }
  const double h2 = 4.0 / n;
  std::mt19937_64 rng(779);
  std::uniform_real_distribution<double> u(0, 1);
  for (bool log_spread : {false, true}) {
    Eigen::VectorXd w(n);
    for (long i = 0; i < n; ++i) w[i] = h2 * (log_spread ? std::pow(10.0, 6 * u(rng)) : 1e6 * u(rng));
    const double t = time_diagram<2>(base, w, square, runs, &total);
    std::printf("| uniform, weights %s over 1e6 h^2 | %.4f | %.2f | %.15g |\n",
                log_spread ? "log-uniform" : "uniform", t, t / reference, total);
  }
  std::fflush(stdout);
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
  std::string sites_file;
  bool far_only = false;  // only the far-sites / spread-weights table
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick")) max_n = 100000, runs = 3;
    else if (!std::strcmp(argv[k], "--runs") && k + 1 < argc) runs = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--max-n") && k + 1 < argc) max_n = std::atol(argv[++k]);
    else if (!std::strcmp(argv[k], "--sites") && k + 1 < argc) sites_file = argv[++k];
    else if (!std::strcmp(argv[k], "--far-only")) far_only = true;
    else {
      std::fprintf(stderr, "usage: bench_cells [--quick] [--runs R] [--max-n N] [--sites FILE] [--far-only]\n");
      return 2;
    }
  }
  if (far_only) {
    far_and_spread(std::min(runs, 3), sites_file);
    return 0;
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
  far_and_spread(std::min(runs, 3), sites_file);
  return 0;
}
