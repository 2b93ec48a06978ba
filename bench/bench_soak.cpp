// Soak: the full optimizer (optimal_power_diagram, short schedules) on a few hundred
// random problems, checking each result:
//   - the energy is finite;
//   - it equals a fresh evaluation of the returned sites and weights (PowerDiagram +
//     EnergyEvaluator, relative 1e-12);
//   - no cell is empty and none is flagged degenerate;
//   - the cell measures sum to the domain's (relative 1e-9).
// Problems: 2D mostly (boxes, disks, convex polygons), some 3D (boxes, balls, a
// tetrahedron); f a built-in, an "aniso:a,b,c", a random rotated anisotropic
// quadratic, or a random formula (muparser); rho = 1 or a random positive formula;
// 5..300 sites (5..60 in 3D); a random initialization.
//
//   bench_soak [--runs N] [--seed S] [--full-schedule] [--init paper|metric|random] [--verbose]
//
// --full-schedule keeps the paper's default schedule, --init forces one initialization
// (both for reproducing a failure: the problem drawn from the seed stays the same).
// Run k uses seed S + k, so a failure printed as "seed X" is reproduced by
// `bench_soak --seed X --runs 1`. Prints runs, failures, peak memory (ru_maxrss) and
// time; exits 1 if any run failed. For the leak check, run it from an ASan build
// (LeakSanitizer is on by default there), see README "Robustness".
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "soak_schedule.h"
#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"

using namespace opd;

namespace {

using Rng = std::mt19937_64;

double uniform(Rng& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
int integer(Rng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}
// A number inside a formula: parenthesized so that "x*-2" never appears.
std::string term(double v) { return "(" + number(v) + ")"; }

Domain2 random_domain2(Rng& rng, std::string& what) {
  const Vec2 c(uniform(rng, -2, 2), uniform(rng, -2, 2));
  switch (integer(rng, 0, 2)) {
    case 0: {
      const Vec2 half(uniform(rng, 0.2, 3), uniform(rng, 0.2, 3));
      what = "box";
      return Domain2::box(c - half, c + half);
    }
    case 1: {
      const int segments = integer(rng, 8, 128);
      const double radius = uniform(rng, 0.3, 2);
      // Centre and radius in full, so that a failure can be rebuilt as a test.
      char text[96];
      std::snprintf(text, sizeof text, "[(%.17g,%.17g) r=%.17g]", c.x(), c.y(), radius);
      what = "disk/" + std::to_string(segments) + text;
      return disk_domain(c, radius, segments);
    }
    default: {
      // Points at sorted angles on an ellipse: a convex polygon.
      const int n = integer(rng, 3, 12);
      std::vector<double> angle(n);
      for (double& a : angle) a = uniform(rng, 0, 2 * M_PI);
      std::sort(angle.begin(), angle.end());
      const double a = uniform(rng, 0.3, 2), b = uniform(rng, 0.3, 2);
      std::vector<Vec2> v;
      for (double t : angle) v.push_back(c + Vec2(a * std::cos(t), b * std::sin(t)));
      what = "polygon/" + std::to_string(n) + "[";
      for (const Vec2& q : v) {
        char text[80];
        std::snprintf(text, sizeof text, "(%.17g,%.17g)", q.x(), q.y());
        what += text;
      }
      what += "]";
      return convex_polygon_domain(v);  // may throw (near-collinear): the caller redraws
    }
  }
}

Domain3 random_domain3(Rng& rng, std::string& what) {
  const Vec3 c(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  switch (integer(rng, 0, 2)) {
    case 0: {
      const Vec3 half(uniform(rng, 0.3, 2), uniform(rng, 0.3, 2), uniform(rng, 0.3, 2));
      what = "box";
      return Domain3::box(c - half, c + half);
    }
    case 1: {
      const int level = integer(rng, 0, 2);
      what = "ball/" + std::to_string(level);
      return ball_domain(c, uniform(rng, 0.4, 2), level);
    }
    default: {
      const double s = uniform(rng, 0.5, 3);
      what = "tetrahedron";
      return Domain3::convex({{Vec3(-1, 0, 0), -c.x()},
                              {Vec3(0, -1, 0), -c.y()},
                              {Vec3(0, 0, -1), -c.z()},
                              {Vec3(1, 1, 1), c.sum() + s}});
    }
  }
}

// The text of a random target function in D dimensions.
std::string random_f(Rng& rng, int dim) {
  switch (integer(rng, 0, 3)) {
    case 0: {
      const std::vector<std::string> names = builtin_field_names();
      return names[std::size_t(integer(rng, 0, int(names.size()) - 1))];
    }
    case 1:
      return "aniso:" + number(std::pow(10.0, uniform(rng, -1, 3))) + "," + number(std::pow(10.0, uniform(rng, -1, 2))) +
             "," + number(uniform(rng, 0.1, 10));
    case 2: {
      // A quadratic with eigenvalues over up to 1e3 and a random rotation.
      const double l1 = std::pow(10.0, uniform(rng, 0, 3)), l2 = 1, t = uniform(rng, 0, M_PI);
      const double c = std::cos(t), s = std::sin(t);
      const double a = l1 * c * c + l2 * s * s, b = l1 * s * s + l2 * c * c, h = (l1 - l2) * c * s;
      std::string f = term(a) + "*x^2+" + term(b) + "*y^2+" + term(2 * h) + "*x*y+" + term(uniform(rng, -1, 1)) + "*x";
      if (dim == 3) f += "+" + term(std::pow(10.0, uniform(rng, 0, 2))) + "*z^2";
      return f;
    }
    default: {
      const std::vector<std::string> pieces{"sin(" + term(uniform(rng, 0.5, 4)) + "*x)",
                                            "cos(" + term(uniform(rng, 0.5, 4)) + "*y)",
                                            "exp(-" + term(uniform(rng, 0.1, 2)) + "*(x^2+y^2))",
                                            "tanh(" + term(uniform(rng, 1, 10)) + "*(x-y))",
                                            "x^4", "y^3", "x*y",
                                            "sqrt(1+x^2+y^2)",
                                            dim == 3 ? "z^2*x" : "x^2"};
      std::string f;
      for (int k = integer(rng, 1, 4); k > 0; --k) {
        if (!f.empty()) f += "+";
        f += term(uniform(rng, -5, 5)) + "*" + pieces[std::size_t(integer(rng, 0, int(pieces.size()) - 1))];
      }
      return f;
    }
  }
}

std::string random_rho(Rng& rng) {
  if (integer(rng, 0, 3) != 0) return "";
  return "1+" + term(uniform(rng, 0.1, 0.9)) + "*sin(" + term(uniform(rng, 0.5, 3)) + "*x+y)";
}

struct Problem {
  int dim = 2;
  std::string domain, f, rho, init;
  int n = 0;
  std::string schedule;  // the short schedule's draws (batches, stage iterations)
};

template <int D>
std::string check_run(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                      const MesherOptions& options) {
  const MeshResult<D> result = optimal_power_diagram<D>(domain, f, rho, options);
  if (!std::isfinite(result.energy)) return "energy not finite: " + number(result.energy);
  if (result.sites.size() != options.n_sites)
    return std::to_string(result.sites.size()) + " sites returned for " + std::to_string(options.n_sites);
  PowerDiagram<D> diagram;
  diagram.compute(result.sites.positions, result.sites.weights, domain, DiagramOptions{options.threads});
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> fresh;
  EnergyOptions e = options.local.energy;
  e.gradient = false;
  evaluator.evaluate(diagram, result.sites.positions, f, rho, e, fresh);
  std::string problems;
  if (!(std::abs(fresh.energy - result.energy) <= 1e-12 * std::abs(fresh.energy)))
    problems += "energy " + number(result.energy) + " but a fresh evaluation gives " + number(fresh.energy) + "; ";
  if (diagram.n_empty() != 0 || result.n_empty != 0)
    problems += std::to_string(diagram.n_empty()) + " empty cells (result says " +
                std::to_string(result.n_empty) + "); ";
  if (diagram.n_degenerate() != 0) problems += std::to_string(diagram.n_degenerate()) + " degenerate cells; ";
  if (!(std::abs(diagram.total_measure() - domain.measure()) <= 1e-9 * domain.measure()))
    problems += "measures sum to " + number(diagram.total_measure()) + ", domain " + number(domain.measure()) + "; ";
  return problems;
}

// One seeded run; returns "" on success, else what went wrong.
// `full_schedule`: the paper's default schedule instead of the short one (the same
// random problem: the schedule draws are made either way).
std::string run_one(unsigned long long seed, bool full_schedule, const std::string& force_init, Problem& p) {
  Rng rng(seed);
  p.dim = integer(rng, 0, 4) == 0 ? 3 : 2;
  MesherOptions options;
  options.seed = seed;
  options.n_sites = p.dim == 2 ? integer(rng, 5, 300) : integer(rng, 5, 60);
  const int batches = integer(rng, 1, 3);
  const int position_iterations = integer(rng, 0, 1), weight_iterations = integer(rng, 0, 1);
  p.schedule = full_schedule ? "full schedule"
                             : "batches=" + std::to_string(batches) + " position_iterations=" +
                                   std::to_string(position_iterations) +
                                   " weight_iterations=" + std::to_string(weight_iterations);
  if (!full_schedule) soak::apply_short_schedule(options, batches, position_iterations, weight_iterations);
  const int init = integer(rng, 0, 2);
  options.init = init == 0 ? Init::paper : init == 1 ? Init::metric : Init::random;
  if (!force_init.empty()) options.init = parse_init(force_init);
  p.n = options.n_sites;
  p.init = init_name(options.init);
  p.f = random_f(rng, p.dim);
  p.rho = random_rho(rng);
  const std::unique_ptr<ScalarField> f = make_field(p.f);
  const std::unique_ptr<ScalarField> rho = p.rho.empty() ? nullptr : make_field(p.rho);
  for (int attempt = 0;; ++attempt) {
    try {
      if (p.dim == 2) {
        const Domain2 domain = random_domain2(rng, p.domain);
        return check_run<2>(domain, *f, rho.get(), options);
      }
      const Domain3 domain = random_domain3(rng, p.domain);
      return check_run<3>(domain, *f, rho.get(), options);
    } catch (const std::invalid_argument& e) {
      // A random polygon too thin to be a domain: draw another one (the message
      // names the domain); anything else is a failure.
      if (std::string(e.what()).rfind("convex polygon", 0) != 0 || attempt == 10) throw;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 300;
  unsigned long long seed = 1;
  bool verbose = false, full_schedule = false;
  std::string force_init;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--runs" && k + 1 < argc) {
      runs = std::atoi(argv[++k]);
    } else if (a == "--seed" && k + 1 < argc) {
      seed = std::strtoull(argv[++k], nullptr, 10);
    } else if (a == "--verbose") {
      verbose = true;
    } else if (a == "--init" && k + 1 < argc) {
      force_init = argv[++k];
    } else if (a == "--full-schedule") {
      full_schedule = true;
    } else {
      std::fprintf(stderr, "usage: bench_soak [--runs N] [--seed S] [--full-schedule] [--init paper|metric|random] [--verbose]\n");
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  int failures = 0;
  for (int k = 0; k < runs; ++k) {
    Problem p;
    std::string problem;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      problem = run_one(seed + k, full_schedule, force_init, p);
    } catch (const std::exception& e) {
      problem = std::string("exception: ") + e.what();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string description = std::to_string(p.dim) + "D " + p.domain + " n=" + std::to_string(p.n) +
                                    " init=" + p.init + " f=\"" + p.f + "\"" + (p.rho.empty() ? "" : " rho=\"" + p.rho + "\"") + " " + p.schedule;
    if (!problem.empty()) {
      ++failures;
      std::printf("FAIL seed %llu (%s): %s\n", seed + k, description.c_str(), problem.c_str());
    } else if (verbose) {
      std::printf("ok   seed %llu (%s) %.2f s\n", seed + k, description.c_str(), seconds);
    }
    if ((k + 1) % 25 == 0 && k + 1 < runs)
      std::printf("... %d runs, %d failures, %.0f s\n", k + 1, failures,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    std::fflush(stdout);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("bench_soak: %d runs (seeds %llu..%llu), %d failures, peak memory %.1f MiB, %.1f s\n", runs, seed,
              seed + runs - 1, failures, usage.ru_maxrss / 1024.0, seconds);
  return failures ? 1 : 0;
}
