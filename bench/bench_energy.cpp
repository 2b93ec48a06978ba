// bench_energy: OPD energy + full gradient evaluations on the common input
// family (N uniform random sites in [-1,1]^d, weights r^2, r ~ U[0.25h, 0.5h]),
// for a built-in f and the same f as a muparser formula, 1 and 2 threads.
// Prints cells/s of the integration alone (diagram given) and of a whole
// evaluation (diagram + integration, what the optimizer pays per step), medians.
// The built-in rows again with the sites in Morton order (spatial_order.h, as
// the optimizer numbers them) against the random order they are drawn in.
//
// usage: bench_energy [--quick] [--runs R]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "bench_common.h"
#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/formula_field.h"
#include "opd/spatial_order.h"

using namespace opd;
using namespace opd::bench;

namespace {

struct Rates {
  double integrate, total, energy;
};

template <int D>
Rates measure(long n, const ScalarField& f, int threads, int runs, bool spatial = false) {
  SiteSet s = random_sites(D, n, -1, 1, true, 777);
  if (spatial) {
    const std::vector<int> order = spatial_order<D>(Points<D>(s.positions));
    Eigen::MatrixXd positions = s.positions;
    Eigen::VectorXd weights = s.weights;
    for (long k = 0; k < n; ++k) positions.col(k) = s.positions.col(order[k]), weights[k] = s.weights[order[k]];
    s.positions = positions;
    s.weights = weights;
  }
  const Points<D> sites = s.positions;
  const Domain<D> domain = Domain<D>::box(Vec<D>::Constant(-1), Vec<D>::Constant(1));
  PowerDiagram<D> diagram;
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> result;
  EnergyOptions options;
  options.threads = threads;
  std::vector<double> integrate, total;
  for (int r = 0; r < runs; ++r) {
    diagram = PowerDiagram<D>();  // fresh: no hints from the previous run (see bench_cells)
    const double t0 = now();
    diagram.compute(sites, s.weights, domain, DiagramOptions{threads});
    const double t1 = now();
    evaluator.evaluate(diagram, sites, f, nullptr, options, result);
    const double t2 = now();
    integrate.push_back(n / (t2 - t1));
    total.push_back(n / (t2 - t0));
  }
  return {median(integrate), median(total), result.energy};
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  long max_n = 100000;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick")) max_n = 10000, runs = 3;
    else if (!std::strcmp(argv[k], "--runs") && k + 1 < argc) runs = std::atoi(argv[++k]);
    else {
      std::fprintf(stderr, "usage: bench_energy [--quick] [--runs R]\n");
      return 2;
    }
  }
  std::printf("| d | N | f | threads | integrate cells/s | per thread | diagram+integrate cells/s | per thread | formula/built-in time | energy |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int dim : {2, 3}) {
    const std::string name = dim == 2 ? "aniso100" : "fig15";
    const std::unique_ptr<ScalarField> builtin = make_builtin_field(name);
    const FormulaField formula(builtin_formula(name));
    for (long n = 1000; n <= max_n; n *= 10)
      for (int threads : {1, 2}) {
        Rates b{}, f{};
        for (int which = 0; which < 2; ++which) {
          const ScalarField& field = which == 0 ? *builtin : static_cast<const ScalarField&>(formula);
          const Rates r = dim == 2 ? measure<2>(n, field, threads, runs) : measure<3>(n, field, threads, runs);
          (which == 0 ? b : f) = r;
        }
        std::printf("| %d | %ld | %s (built-in) | %d | %.3g | %.3g | %.3g | %.3g | | %.10g |\n", dim, n,
                    builtin_formula(name).c_str(), threads, b.integrate, b.integrate / threads, b.total,
                    b.total / threads, b.energy);
        std::printf("| %d | %ld | %s (formula) | %d | %.3g | %.3g | %.3g | %.3g | %.2f | %.10g |\n", dim, n,
                    builtin_formula(name).c_str(), threads, f.integrate, f.integrate / threads, f.total,
                    f.total / threads, b.integrate / f.integrate, f.energy);
        const Rates m = dim == 2 ? measure<2>(n, *builtin, threads, runs, true) : measure<3>(n, *builtin, threads, runs, true);
        std::printf("| %d | %ld | %s (built-in, Morton order) | %d | %.3g | %.3g | %.3g | %.3g | | %.10g |\n", dim, n,
                    builtin_formula(name).c_str(), threads, m.integrate, m.integrate / threads, m.total,
                    m.total / threads, m.energy);
        std::fflush(stdout);
      }
  }
  return 0;
}
