// `opd mesh`: an optimal power diagram (or the OVT / CVT baseline) of n sites,
// written to DIR: sites.csv, report.json, the cells (VTU, OBJ, OFF) and pictures.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "atomic_file.h"
#include "commands.h"
#include "data_field_outputs.h"
#include "interrupt.h"
#include "mesh_analysis.h"
#include "mesh_files.h"
#include "opd/builtin_fields.h"
#include "opd/data_field.h"
#include "opd/image_field.h"
#include "opd/mesh_field.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "opd/formula_field.h"
#include "opd/mesher.h"
#include "opd/ovt.h"
#include "opd/mesh_cleanup.h"
#include "opd/polytopal_mesh.h"
#include "opd/quadrature.h"
#include "opd/site_operations.h"
#include "presets.h"
#include "progress.h"

namespace opd::app {
namespace {

struct MeshCommandOptions {
  std::string f = "aniso100", rho, domain = "box:-1,1,-1,1", method = "opd", init = "paper", output = "opd-out";
  std::string preset;
  std::string sites;  // start from these sites instead of an initialization
  int n = 1000, threads = 0, quadrature = EnergyOptions{}.quadrature_degree, subdivision = 0;
  unsigned long long seed = 1;
  bool quiet = false, svg_sites = false, cell_soup = false;
  double min_edge = 0;  // --min-edge: short-edge clean-up (0: off)
  std::string split = "long";
  std::string solver = "auto";
  MesherOptions mesher;
};

void make_directory(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw std::runtime_error("output \"" + dir + "\" exists and is not a directory");
    return;
  }
  if (mkdir(dir.c_str(), 0777) != 0)
    throw std::runtime_error("cannot create output directory \"" + dir + "\": " + std::strerror(errno));
}

// A built-in's formula (what a reader of a picture's caption wants), or the text as given.
std::string readable(const std::string& field) {
  const std::vector<std::string> names = builtin_field_names();
  const bool builtin = std::find(names.begin(), names.end(), field) != names.end() || field.rfind("aniso:", 0) == 0;
  return builtin ? builtin_formula(field) : field;
}

// How a field is evaluated: "built-in", "image", "mesh data", "program" (a formula compiled to a batch
// program, kernel/fields/internal/opd/batch_formula.h) or "muparser" (a formula point by point).
std::string evaluation_of(const ScalarField& field) {
#ifdef OPD_WITH_MUPARSER
  if (const auto* formula = dynamic_cast<const FormulaField*>(&field))
    return formula->evaluates_batches() ? "program" : "muparser";
#endif
  if (dynamic_cast<const ImageField*>(&field)) return "image";
  if (dynamic_cast<const MeshField<2>*>(&field) || dynamic_cast<const MeshField<3>*>(&field)) return "mesh data";
  return "built-in";
}


template <int D>
void write_sites(const std::string& path, const Points<D>& sites, const Eigen::VectorXd& weights) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s << (D == 2 ? "x,y,w\n" : "x,y,z,w\n");
  for (int i = 0; i < sites.cols(); ++i) {
    for (int a = 0; a < D; ++a) s << sites(a, i) << ',';
    s << weights[i] << '\n';
  }
  file.commit();
}

// The OVT / CVT baselines: Lloyd iterations of the metric of f (CVT: of |x|^2),
// rewritten as the equivalent power diagram.
template <int D>
void run_baseline(const MeshCommandOptions& o, const Domain<D>& domain, const ScalarField& f, MeshResult<D>& r,
                  nlohmann::ordered_json& report, double seconds) {
  const std::unique_ptr<ScalarField> paraboloid = make_builtin_field(D == 2 ? "x2y2" : "aniso:1,1,1");
  const ScalarField& g = o.method == "ovt" ? f : *paraboloid;
  Random random(o.seed);
  Points<D> x(D, o.n);
  for (int i = 0; i < o.n; ++i) x.col(i) = random_point<D>(domain, random);
  PowerDiagram<D> probe;
  probe.compute(x, Eigen::VectorXd(), domain);
  if (o.method == "ovt" && !is_convex_on<D>(probe, g))
    throw std::runtime_error("--method ovt needs a convex f, and \"" + o.f + "\" is not convex on the domain");
  LloydOptions lloyd;
  lloyd.iterations = o.mesher.lloyd_iterations;
  lloyd.threads = o.threads;
  const int iterations = ovt_lloyd<D>(x, domain, g, lloyd);
  ovt_power_diagram<D>(x, g, r.sites.positions, r.sites.weights);
  PowerDiagram<D> diagram;
  diagram.compute(r.sites.positions, r.sites.weights, domain);
  report["ovt_energy"] = ovt_energy<D>(diagram, x, g);
  report["lloyd_iterations"] = iterations;
  fit_power_diagram_in_box<D>(r.sites.positions, r.sites.weights, domain.bounding_box());
  r.stages.push_back(MeshStage{"lloyd", seconds, 0, 0, 0});
}

// The sites of --sites, checked against the domain (dimension, bounding box).
template <int D>
SitesFile start_sites(const MeshCommandOptions& o, const Domain<D>& domain) {
  SitesFile start = read_sites_csv(o.sites);
  require_same_dimension(start, o.domain);
  try {
    check_start<D>(domain, WeightedSites<D>(Points<D>(start.positions), start.weights));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(o.sites + ": " + e.what());
  }
  return start;
}

template <int D>
int run_mesh(const MeshCommandOptions& o_in, const Domain<D>& domain) {
  MeshCommandOptions o = o_in;
  const SitesFile given = o.sites.empty() ? SitesFile{} : start_sites<D>(o, domain);
  if (!o.sites.empty()) o.n = int(given.positions.cols());
  const std::unique_ptr<ScalarField> f = load_field<D>(o.f, domain);
  const std::unique_ptr<ScalarField> rho = o.rho.empty() ? nullptr : load_field<D>(o.rho, domain);
  MesherOptions m = o.mesher;
  m.n_sites = o.n;
  m.seed = o.seed;
  m.init = parse_init(o.init);
  m.split_axis = o.split == "short" ? SplitAxis::short_axis : o.split == "long" ? SplitAxis::long_axis : SplitAxis::metric_axis;
  m.local.solver = o.solver == "lbfgsb" ? Solver::lbfgsb : o.solver == "projected" ? Solver::projected : Solver::automatic;
  m.threads = o.threads;
  m.local.energy.quadrature_degree = o.quadrature;
  m.local.energy.subdivision = o.subdivision;
  m = m.resolved(D);  // the caps, for the progress estimate
  m.check();
  make_directory(o.output);
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };

  InterruptGuard interrupts;
  ProgressDisplay progress(ProgressDisplay::choose(o.quiet), m);
  const MeshProgressCallback report_progress = [&progress](const MeshProgress& p) { return progress.update(p); };

  nlohmann::ordered_json report;
  MeshResult<D> r;
  if (o.method == "opd") {
    r = o.sites.empty()
            ? optimal_power_diagram<D>(domain, *f, rho.get(), m, report_progress)
            : optimal_power_diagram<D>(domain, *f, rho.get(), m,
                                       WeightedSites<D>(Points<D>(given.positions), given.weights), report_progress);
    progress.finish();
  } else {
    run_baseline<D>(o, domain, *f, r, report, seconds());
  }
  // Everything reported is a fresh evaluation of the written sites.
  const MeshAnalysis<D> mesh = analyze_mesh<D>(r.sites.positions, r.sites.weights, domain, *f, rho.get(), o.quadrature, o.threads);
  if (!r.stages.empty() && o.method != "opd") r.stages.back().energy = mesh.objective_energy;

  write_sites<D>(o.output + "/sites.csv", r.sites.positions, r.sites.weights);
  std::ostringstream caption;
  caption.precision(4);
  caption << (o.preset.empty() ? "" : o.preset + ": ") << "f = " << readable(o.f)
          << (o.rho.empty() ? "" : ", rho = " + readable(o.rho))
          << ", " << o.n << " sites, " << o.method << ", E = " << mesh.energy.energy;
  // The conforming mesh the files are written from, and its checks.
  MeshBuildReport built;
  PolytopalMesh<D> polytopes = build_mesh<D>(mesh.diagram, domain, &built);
  nlohmann::ordered_json cleanup;
  if (o.min_edge > 0) {
    if constexpr (D == 3) {
      throw std::runtime_error("--min-edge: the short-edge clean-up is implemented for 2D meshes only");
    } else {
      // The cleaned cells are no longer a power diagram: their energy with their own best fits.
      const int degree = std::min(mesh.reference_degree, max_triangle_degree());
      CleanupReport c;
      const double before = partition_energy(polytopes, *f, rho.get(), degree);
      polytopes = collapse_short_edges(polytopes, o.min_edge, &c);
      const double after = partition_energy(polytopes, *f, rho.get(), degree);
      cleanup["min_edge"] = o.min_edge;
      cleanup["collapsed"] = c.collapsed;
      cleanup["skipped"] = c.skipped;
      cleanup["short_edges_before"] = c.short_edges_before;
      cleanup["short_edges_after"] = c.short_edges_after;
      cleanup["min_edge_ratio_before"] = c.min_edge_ratio_before;
      cleanup["min_edge_ratio_after"] = c.min_edge_ratio_after;
      cleanup["energy_before"] = before;  // the diagram's cells, with this rule
      cleanup["energy_after"] = after;
      cleanup["quadrature"] = degree;
    }
  }
  const MeshChecks checks = check_mesh<D>(polytopes, domain);
  std::vector<std::string> files = {"sites.csv"};
  for (const std::string& name : write_mesh_files<D>(o.output, mesh, polytopes, r.sites.positions, domain,
                                                     MeshFilesOptions{caption.str(), o.svg_sites, o.cell_soup}))
    files.push_back(name);
  const nlohmann::ordered_json data_outputs = write_data_field_outputs<D>(o.output, *f, mesh, r.sites.positions, r.sites.weights, files);
  files.push_back("report.json");

  report["dim"] = D;
  report["n_sites"] = r.sites.size();  // fewer than n if cancelled early
  report["n_empty"] = mesh.energy.n_empty;
  report["energy"] = mesh.energy.energy;  // reference rule; stages: the working rule's
  report["energy_quadrature_error"] = mesh.energy_error;
  report["objective_energy"] = mesh.objective_energy;
  report["f"] = o.f;
  report["rho"] = o.rho.empty() ? "1" : o.rho;
  report["f_evaluation"] = evaluation_of(*f);
  if (rho) report["rho_evaluation"] = evaluation_of(*rho);
  report["domain"] = o.domain;
  if (!o.preset.empty()) report["preset"] = o.preset;
  report["seed"] = o.seed;
  report["method"] = o.method;
  if (o.method == "opd") {
    report["init"] = r.from_start ? "sites" : init_name(r.init_used);
    if (r.from_start) report["start"] = o.sites;
    report["frame_stretch"] = r.frame_stretch;
  }
  report["quadrature"] = o.quadrature;
  if (o.subdivision) report["subdivision"] = o.subdivision;
  report["reference_quadrature"] = mesh.reference_degree;
  report["reference_subdivision"] = mesh.reference_subdivision;
  if (!data_outputs.is_null()) report[is_image_spec(o.f) ? "image" : "data_mesh"] = data_outputs;
  report["cancelled"] = r.cancelled;
  nlohmann::ordered_json stages = nlohmann::json::array();
  for (const MeshStage& s : r.stages)
    stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"energy", s.energy},
                      {"accepted", s.accepted}, {"rejected", s.rejected}, {"cut", s.cut}, {"evaluations", s.evaluations}});
  report["stages"] = stages;
  report["total_seconds"] = seconds();
  report["threads"] = o.threads;
  report["version"] = OPD_VERSION;
  nlohmann::ordered_json metrics = mesh.json();
  for (const char* key : {"energy", "energy_quadrature_error", "reference_quadrature", "reference_subdivision", "objective_energy", "n_cells",
                          "n_empty"})
    metrics.erase(key);
  report["metrics"] = metrics;
  report["mesh"] = mesh_json(built, checks);
  if (!cleanup.empty()) report["cleanup"] = cleanup;
  report["files"] = files;
  AtomicFile json(o.output + "/report.json");
  json.stream() << report.dump(2) << '\n';
  json.commit();

  if (!checks.ok())
    std::cerr << "opd mesh: warning: the mesh fails its validity checks (a bug; report.json \"mesh\" has the counts)\n";
  if (!o.quiet) {
    std::cerr << "opd mesh: E = " << mesh.energy.energy << " (degree " << mesh.reference_degree << "; the optimizer's degree "
              << o.quadrature << ": " << mesh.objective_energy << "), " << mesh.energy.n_empty << " empty cells, "
              << seconds() << " s" << (r.cancelled ? " (cancelled: the best result so far)" : "") << '\n';
    std::cout << "wrote " << o.output << "/: " << (D == 2 ? "mesh.svg (cells by error), fitted.svg (the fit)"
                                                       : "cutaway.svg, exterior.svg (cells by error)")
              << ", histograms.svg, cells.vtu / boundary.vtu / fit.vtu / mesh.off / mesh.obj / mesh.txt (the conforming mesh), sites.csv, report.json\n";
  }
  // Interrupted: the files are whole; the exit status still says it was a signal.
  const int signal = interrupt_signal();
  return r.cancelled && signal ? 128 + signal : 0;
}

}  // namespace

Action add_mesh_command(CLI::App& app) {
  auto o = std::make_shared<MeshCommandOptions>();
  CLI::App* cmd = app.add_subcommand("mesh", "Optimal power diagram of n sites for a target function f");
  std::vector<std::string> preset_names;
  for (const Preset& p : presets()) preset_names.push_back(p.name);
  cmd->add_option("--preset", o->preset, "One of the paper's figures (see `opd presets`); other options override it")
      ->check(CLI::IsMember(preset_names));
  cmd->add_option("--f", o->f, "Target function: formula in x, y, z, a built-in name, image:FILE[,channel=C] (PNG / PGM / PPM; domain default box:0,W/H,0,1) or field:FILE[:NAME] (nodal data of a .msh / .vtu mesh)")->capture_default_str();
  cmd->add_option("--rho", o->rho, "Density (as --f: formula, built-in, image: or field:); default 1");
  cmd->add_option("--domain", o->domain, kDomainHelp)->capture_default_str();
  CLI::Option* n_option = cmd->add_option("-n", o->n, "Number of sites")->check(at_least(1))->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed")->capture_default_str();
  cmd->add_option("--method", o->method, "opd | ovt | cvt")->check(CLI::IsMember({"opd", "ovt", "cvt"}))->capture_default_str();
  CLI::Option* init_option = cmd->add_option("--init", o->init, "paper | metric | random")->check(CLI::IsMember({"paper", "metric", "random"}))->capture_default_str();
  cmd->add_option("--sites", o->sites,
                  "Start from these sites (CSV x,y[,w] or x,y,z[,w], e.g. a previous sites.csv) instead of an initialization; n is their count")
      ->excludes(n_option)
      ->excludes(init_option);
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->check(at_least(0));
  cmd->add_option("--quadrature", o->quadrature, "Quadrature degree")->check(at_least(1))->capture_default_str();
  cmd->add_option("--subdivision", o->subdivision,
                  "The optimizer's cell rule on 4^S sub-triangles (8^S sub-tetrahedra) of each fan simplex: for image: / field: data on cells many pixels wide")
      ->check(CLI::Range(0, kMaxSubdivision))->capture_default_str();
  cmd->add_option("--batches", o->mesher.batches, "Initialization batches m")->check(at_least(1))->capture_default_str();
  cmd->add_option("--split", o->split, "Site insertion axis: long | short (the paper's) | metric (the long axis in f's metric)")
      ->check(CLI::IsMember({"metric", "long", "short"}))->capture_default_str();
  cmd->add_option("--lambda", o->mesher.lambda, "Local perturbation factor")->check(at_least(0))->capture_default_str();
  cmd->add_option("--beta", o->mesher.beta, "Weight perturbation factor")->check(at_least(0))->capture_default_str();
  cmd->add_option("--position-iterations", o->mesher.mcm.position_iterations, "MCM cap, positions (default: 10 in 2D, 0 in 3D)")->check(at_least(0));
  cmd->add_option("--weight-iterations", o->mesher.mcm.weight_iterations, "MCM cap, positions+weights (default: 10 in 2D, the paper's 5 in 3D)")->check(at_least(0));
  cmd->add_option("--mcm-trials", o->mesher.mcm.trials, "Perturbations each MCM iteration searches side by side (1: the paper's chain)")
      ->check(at_least(1))->capture_default_str();
  cmd->add_flag("--cut-losers,!--no-cut-losers", o->mesher.mcm.cut_losers,
                "Stop an MCM trial at another's end if it is higher there (default)");
  cmd->add_option("--mcm-rejection-shrink", o->mesher.mcm.rejection_shrink,
                  "After a rejected MCM iteration the next perturbation is this much smaller (1: the paper's)")
      ->check(positive_fraction())->capture_default_str();
  cmd->add_option("--max-rejections", o->mesher.mcm.max_rejections, "MCM stops after this many rejected perturbations in a row")->check(at_least(1))->capture_default_str();
  cmd->add_option("--lbfgs-iterations", o->mesher.local.max_iterations, "L-BFGS iterations per local search")->check(at_least(1))->capture_default_str();
  cmd->add_option("--solver", o->solver, "Local search: projected (L-BFGS projected onto the box) | lbfgsb (LBFGSpp's L-BFGS-B) | auto (projected in 2D, lbfgsb in 3D)")
      ->check(CLI::IsMember({"auto", "projected", "lbfgsb"}))->capture_default_str();
  cmd->add_option("--lbfgs-max-move", o->mesher.local.max_move,
                  "Projected L-BFGS: no step moves a site by more than this many mean site spacings")
      ->check(positive())->capture_default_str();
  cmd->add_option("--lbfgs-history", o->mesher.local.history, "L-BFGS memory (correction pairs)")->check(at_least(1))->capture_default_str();
  cmd->add_option("--batch-lbfgs-iterations", o->mesher.batch_lbfgs_iterations,
                  "L-BFGS iterations after intermediate batches (0: as --lbfgs-iterations)")->check(at_least(0))->capture_default_str();
  cmd->add_option("--mcm-relative-decrease", o->mesher.mcm.relative_decrease,
                  "MCM trials stop when E fell by less than this fraction over the last --mcm-decrease-window L-BFGS iterations (0: converge)")
      ->check(at_least(0))->capture_default_str();
  cmd->add_option("--mcm-remaining-decrease", o->mesher.mcm.remaining_fraction,
                  "MCM trials also stop when the decrease still to come, extrapolated from the last two windows, is below this fraction of E (0: off; default: 3e-4 in 2D, 1e-3 in 3D)")
      ->check(at_least(0));
  cmd->add_option("--mcm-decrease-window", o->mesher.mcm.decrease_window, "L-BFGS iterations the MCM trials' decrease is measured over")
      ->check(at_least(1))->capture_default_str();
  cmd->add_flag("--polish,!--no-polish", o->mesher.polish, "Converge the result after the MCM stages (default)");
  cmd->add_option("--mcm-lbfgs-iterations", o->mesher.mcm.lbfgs_iterations,
                  "L-BFGS iterations after MCM perturbations (0: as --lbfgs-iterations)")->check(at_least(0))->capture_default_str();
  cmd->add_flag("--frame,!--no-frame", o->mesher.metric_frame,
                "Optimize in the mean metric frame of f (default) or in the domain's coordinates");
  cmd->add_option("-o,--output", o->output, "Output directory (default opd-out, or opd-PRESET)");
  cmd->add_flag("--svg-sites", o->svg_sites, "Draw the sites in mesh.svg");
  cmd->add_option("--min-edge", o->min_edge,
                  "2D: collapse mesh edges shorter than this fraction of their cell's diameter, keeping the mesh conforming "
                  "and cells star-shaped (for VEM; the cleaned cells are no longer a power diagram: report.json \"cleanup\")")
      ->check(positive_fraction());
  cmd->add_flag("--cell-soup", o->cell_soup,
                "Also write the per-cell files (cells_soup.vtu, cells.obj, cells.off: every cell its own vertices, one VTK cell per convex part)");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr, no summary");
  return [cmd, o]() -> int {
    if (!*cmd) return 0;
    if (!o->preset.empty()) {
      const Preset& p = find_preset(o->preset);
      // A preset fills in what the command line left out.
      if (!cmd->count("--f")) o->f = p.f;
      if (!cmd->count("--rho")) o->rho = p.rho;
      if (!cmd->count("--domain")) o->domain = p.domain;
      if (!cmd->count("-n")) o->n = p.n;
      if (!cmd->count("--output")) o->output = "opd-" + p.name;
    }
    // An image without --domain: its own aspect ratio, box:0,W/H,0,1.
    if (!cmd->count("--domain") && o->preset.empty() && is_image_spec(o->f)) o->domain = implied_domain(o->f);
    if (!o->sites.empty() && o->method != "opd")
      throw std::runtime_error("--sites starts the opd method only, not --method " + o->method);
    int status = 0;
    with_domain(o->domain, [&](const auto& domain) {
      status = run_mesh<std::decay_t<decltype(domain)>::dimension>(*o, domain);
    });
    return status;
  };
}

}  // namespace opd::app
