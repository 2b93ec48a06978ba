// bench_paper: the paper's Table 1 cases (function, domain, density and site
// count from the figure captions), run with the default schedule. Prints per
// row the energy after each stage (the optimizer's working quadrature rule),
// the final energy with the reference rule (reference_energy.h: what the
// medians, the comparisons and the OVT rows use), seconds per stage, the
// total, the paper's total and the speed-up; the paper's own pipeline (--init paper) for
// comparison with --compare-init; OVT for Figs 13 and 14 (Fig. 15 with --3d).
// --seeds K reports medians over K seeds; --reference adds the energy of the
// paper's pipeline as written (no metric frame, short-axis insertion, every
// batch and every MCM local search converged) over the same seeds: the bar each row's energy must meet.
//
// usage: bench_paper [--quick] [--3d] [--compare-init] [--no-frame] [--only FIG] [--seed S] [--seeds K] [--reference]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "opd/domain_spec.h"
#include "opd/builtin_fields.h"
#include "opd/mesher.h"
#include "opd/metrics.h"
#include "opd/ovt.h"
#include "opd/reference_energy.h"
#include "opd/site_operations.h"

using namespace opd;
using namespace opd::bench;

namespace {

// "mean +- std" of a metric over the cells (the paper's histograms, in brief).
std::string spread(const std::vector<double>& values) {
  const Summary s = summarize(values);
  char text[64];
  std::snprintf(text, sizeof text, "%.3g +- %.2g", s.mean, s.stddev);
  return text;
}

template <int D>
void quality_row(const char* label, const char* figure, int n, double energy, const ApproximationErrors& e,
                 const CellMetrics& m) {
  std::printf("| %s | %s | %d | %.4g | %.4g | %.4g | %s | %s | %s |\n", figure, label, n, energy, e.l1, e.l2,
              spread(m.hessian_variation).c_str(), spread(m.shape_ratio).c_str(), spread(m.modified_area).c_str());
}

struct Case {
  const char* figure;
  int dim;
  const char* f;
  const char* rho;     // "" for none
  const char* domain;
  int n;
  double paper_seconds;  // Table 1: initialization + position + position-weight
  double paper_energy;   // where the paper prints one, else 0
};

// Table 1 of the paper. Row 14 is garbled in the source text (1028 + 23 s are
// the only times given); Fig. 14's caption says 2000 sites.
const std::vector<Case> kCases = {
    {"1a", 2, "x2y2", "", "box:-1,1,-1,1", 50, 0.1 + 1.6 + 2.4, 0},
    {"1b", 2, "x4y4", "", "box:-1,1,-1,1", 200, 49 + 65 + 72, 0},
    {"1c", 2, "xy", "", "box:-1,1,-1,1", 800, 32 + 18.8 + 17.6, 0},
    {"5d", 2, "x2y2", "", "box:-1,1,-1,1", 1000, 0, 6.095e-7},
    {"6b/13", 2, "aniso100", "", "box:-1,1,-1,1", 1000, 598 + 200 + 354, 7.115e-5},
    {"7", 2, "quartic_shift", "", "box:-10,10,-10,10", 2000, 270 + 213 + 109, 0},
    {"8", 2, "sincos", "", "disk:0,0,1,128", 500, 56 + 27.8 + 44.8, 0},
    {"9a", 2, "cubic2", "", "box:-1,1,-1,1", 800, 78 + 59.7 + 43.3, 0},
    {"9b", 2, "cubic2", "paper_density", "box:-1,1,-1,1", 800, 78 + 59.7 + 43.3, 0},
    {"14", 2, "fig14", "", "box:-1,1,-1,1", 2000, 1028 + 23, 0},
    {"10", 3, "radial3", "", "ball:0,0,0,1,2", 500, 860 + 414 + 186, 0},
    // Fig. 11: our own model (data/bracket.geo, an L bracket with two bolt
    // holes, ~1500 tetrahedra) for the paper's unnamed one; cell aspect ratios
    // 1, 2, 8 are Hessian ratios 1, 4, 64.
    {"11a", 3, "aniso:1,1,1", "", "mesh:" OPD_DATA_DIR "/bracket.msh", 2000, 1731 + 3615 + 245, 0},
    {"11b", 3, "aniso:4,1,1", "", "mesh:" OPD_DATA_DIR "/bracket.msh", 2000, 1731 + 3615 + 245, 0},
    {"11c", 3, "aniso:64,1,1", "", "mesh:" OPD_DATA_DIR "/bracket.msh", 2000, 1731 + 3615 + 245, 0},
    // Table 1's row 12(a) is garbled (no site count: 1694, 3521, 283 are read
    // as the three times); 12(b) has 1000 sites.
    {"12a", 3, "cubic3", "", "box:-1,1,-1,1,-1,1", 1000, 1694 + 3521 + 283, 0},
    {"12b", 3, "cubic3", "paper_density3", "box:-1,1,-1,1,-1,1", 1000, 63 + 67 + 615, 0},
    {"15", 3, "fig15", "", "box:-1,1,-1,1,-1,1", 1000, 36 + 128.6, 0},
};

template <int D>
Domain<D> domain_of(const std::string& spec);
template <>
Domain2 domain_of<2>(const std::string& spec) { return parse_domain<2>(spec); }
template <>
Domain3 domain_of<3>(const std::string& spec) { return parse_domain<3>(spec); }

// How a row is meshed: the default pipeline, or the paper's own (section 5
// as written: domain coordinates, short-axis insertion, every batch converged).
template <int D>
MeshResult<D> mesh(const Case& c, Init init, bool quick, bool frame, bool paper_pipeline,
                   unsigned long long seed) {
  const Domain<D> domain = domain_of<D>(c.domain);
  const std::unique_ptr<ScalarField> f = make_builtin_field(c.f);
  const std::unique_ptr<ScalarField> rho = *c.rho ? make_builtin_field(c.rho) : nullptr;
  MesherOptions o;
  o.n_sites = quick ? std::max(20, c.n / 10) : c.n;
  o.init = init;
  o.seed = seed;
  o.metric_frame = frame && !paper_pipeline;
  if (paper_pipeline) {
    o.split_axis = SplitAxis::short_axis;
    o.batch_lbfgs_iterations = 0;
    o.mcm.lbfgs_iterations = 0;
    o.mcm.trials = 1;
    o.mcm.relative_decrease = 0;
    o.mcm.remaining_fraction = 0;
    o.mcm.rejection_shrink = 1;
    o.local.solver = Solver::lbfgsb;
    o.polish = false;
    o.mcm.position_iterations = 20;
    o.mcm.weight_iterations = 5;
  }
  if (quick) o.mcm.position_iterations = std::min(3, *o.resolved(D).mcm.position_iterations), o.mcm.weight_iterations = 1;
  return optimal_power_diagram<D>(domain, *f, rho.get(), o);
}

// The median of the values (the upper one of an even count).
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One table row: stage energies and times of the run of median final energy
// over `seeds` seeds, the median total time, and with `reference` the median
// energy the paper's own pipeline reaches over the same seeds.
template <int D>
void run(const Case& c, Init init, bool quick, bool frame, unsigned long long seed, int seeds, bool reference) {
  std::vector<MeshResult<D>> runs;
  std::vector<double> energies, totals, reference_energies;
  for (int k = 0; k < seeds; ++k) {
    runs.push_back(mesh<D>(c, init, quick, frame, false, seed + k));
    energies.push_back(runs.back().reference_energy);
    totals.push_back(runs.back().total_seconds);
    if (reference) reference_energies.push_back(mesh<D>(c, init, quick, frame, true, seed + k).reference_energy);
  }
  const double energy = median(energies), total = median(totals);
  const MeshResult<D>& r = *std::find_if(runs.begin(), runs.end(), [&](const MeshResult<D>& x) { return x.reference_energy == energy; });
  int empty = 0;
  for (const MeshResult<D>& x : runs) empty = std::max(empty, x.n_empty);
  // The shipped mesh by its path in the repository, not this checkout's.
  std::string shown = c.domain;
  if (const std::size_t at = shown.find(OPD_DATA_DIR); at != std::string::npos)
    shown.replace(at, std::strlen(OPD_DATA_DIR), "data");
  std::printf("| %s | %s%s%s | %s | %d | %s", c.figure, builtin_formula(c.f).c_str(), *c.rho ? ", rho " : "",
              *c.rho ? c.rho : "", shown.c_str(), r.sites.size(), init_name(r.init_used));
  if (r.frame_stretch > 1) std::printf(", frame %.2g:1", r.frame_stretch);
  for (const char* name : {"init", "positions", "positions+weights", "polish"}) {
    const auto s = std::find_if(r.stages.begin(), r.stages.end(), [&](const MeshStage& x) { return x.name == name; });
    if (s == r.stages.end())
      std::printf(" | -");
    else
      std::printf(" | %.4g (%.1f s)", s->energy, s->seconds);
  }
  std::printf(" | %.4g (%.0e) | %.1f | ", r.reference_energy, r.reference_error, total);
  if (c.paper_seconds > 0 && !quick)
    std::printf("%.0f | %.0fx", c.paper_seconds, c.paper_seconds / total);
  else
    std::printf(" | ");
  if (reference)
    std::printf(" | %.4g (%.3f)", median(reference_energies), energy / median(reference_energies));
  else
    std::printf(" | ");
  if (c.paper_energy > 0)
    std::printf(" | %.4g | %d |\n", c.paper_energy, empty);
  else
    std::printf(" |  | %d |\n", empty);
  std::fflush(stdout);
}

// OPD (default pipeline) against OVT (Lloyd) on the same f: energies, the L1
// and L2 errors of each method's own approximant, and the quality measures.
template <int D>
void compare_with_ovt(const Case& c, bool quick, unsigned long long seed) {
  const Domain<D> domain = domain_of<D>(c.domain);
  const std::unique_ptr<ScalarField> f = make_builtin_field(c.f);
  const int n = quick ? std::max(20, c.n / 10) : c.n;
  MesherOptions o;
  o.n_sites = n;
  o.seed = seed;
  if (quick) o.mcm.position_iterations = std::min(3, *o.resolved(D).mcm.position_iterations), o.mcm.weight_iterations = 1;
  const MeshResult<D> r = optimal_power_diagram<D>(domain, *f, nullptr, o);
  PowerDiagram<D> d;
  d.compute(r.sites.positions, r.sites.weights, domain);
  const EnergyResult<D> e = reference_energy<D>(d, r.sites.positions, *f, nullptr, 0).cells;
  quality_row<D>("OPD", c.figure, n, e.energy, opd_errors<D>(d, e.fit, *f, nullptr, kReferenceQuadratureDegree),
                 cell_metrics<D>(d, *f, nullptr));

  Random random(seed);
  Points<D> x(D, n), p;
  for (int i = 0; i < n; ++i) x.col(i) = random_point<D>(domain, random);
  ovt_lloyd<D>(x, domain, *f, LloydOptions{});
  Eigen::VectorXd w;
  ovt_power_diagram<D>(x, *f, p, w);
  PowerDiagram<D> ovt;
  ovt.compute(p, w, domain);
  const double opd_energy_of_ovt = reference_energy<D>(ovt, p, *f, nullptr, 0).cells.energy;
  quality_row<D>("OVT", c.figure, n, opd_energy_of_ovt, ovt_errors<D>(ovt, x, *f, nullptr, kReferenceQuadratureDegree),
                 cell_metrics<D>(ovt, *f, nullptr));
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, three = false, compare = false, frame = true;
  const char* only = nullptr;
  unsigned long long seed = 1;
  int seeds = 1;
  bool reference = false;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick")) quick = true;
    else if (!std::strcmp(argv[k], "--3d")) three = true;
    else if (!std::strcmp(argv[k], "--compare-init")) compare = true;
    else if (!std::strcmp(argv[k], "--no-frame")) frame = false;
    else if (!std::strcmp(argv[k], "--only") && k + 1 < argc) only = argv[++k];
    else if (!std::strcmp(argv[k], "--seed") && k + 1 < argc) seed = std::strtoull(argv[++k], nullptr, 10);
    else if (!std::strcmp(argv[k], "--seeds") && k + 1 < argc) seeds = std::max(1, std::atoi(argv[++k]));
    else if (!std::strcmp(argv[k], "--reference")) reference = true;
    else {
      std::fprintf(stderr, "usage: bench_paper [--quick] [--3d] [--compare-init] [--no-frame] [--only FIG] [--seed S] [--seeds K] [--reference]\n");
      return 2;
    }
  }
  if (seeds > 1)
    std::printf("Median over seeds %llu..%llu: stages of the run of median energy, median total time.\n\n", seed,
                seed + seeds - 1);
  std::printf("| fig | f | domain | n | init | E after init (s) | E after positions (s) | E after positions+weights (s) | E after polish (s) | E, reference rule (error) | total s | paper s | speed-up | paper's pipeline E (ours / it) | paper E | empty |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : kCases) {
    if ((c.dim == 3) != three || (only && std::strcmp(c.figure, only))) continue;
    for (Init init : compare ? std::vector<Init>{Init::paper, Init::metric} : std::vector<Init>{Init::paper}) {
      if (c.dim == 2)
        run<2>(c, init, quick, frame, seed, seeds, reference);
      else
        run<3>(c, init, quick, frame, seed, seeds, reference);
    }
  }
  if (three && !only) {
    std::printf("\nOPD vs OVT (Fig. 15): OPD energy of the cells, L1 / L2 error of each method's own\n"
                "approximant (OPD: best fits, OVT: tangent planes), per-cell measures as mean +- std.\n\n"
                "| fig | method | n | OPD energy | L1 | L2 | Hessian variation | shape ratio | modified area |\n"
                "|---|---|---|---|---|---|---|---|---|\n");
    for (const Case& c : kCases)
      if (!std::strcmp(c.figure, "15")) compare_with_ovt<3>(c, quick, seed);
  }
  if (!three && !only) {
    std::printf("\nOPD vs OVT (Figs 13, 14): OPD energy of the cells, L1 / L2 error of each method's own\n"
                "approximant (OPD: best fits, OVT: tangent planes), per-cell measures as mean +- std.\n\n"
                "| fig | method | n | OPD energy | L1 | L2 | Hessian variation | shape ratio | modified area |\n"
                "|---|---|---|---|---|---|---|---|---|\n");
    for (const Case& c : kCases)
      if (!std::strcmp(c.figure, "6b/13") || !std::strcmp(c.figure, "14")) compare_with_ovt<2>(c, quick, seed);
  }
  return 0;
}
