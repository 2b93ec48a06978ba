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
#include <cstdio>
#include <fstream>
#include <set>
#include <sys/stat.h>
#include <thread>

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
#include "run_checks.h"
#include "threads.h"

namespace opd::app {
namespace {

struct MeshCommandOptions {
  std::string f = "aniso100", rho, domain = "box:-1,1,-1,1", method = "opd", init = "paper", output = "opd-out";
  std::string preset;
  std::string sites;  // start from these sites instead of an initialization
  std::string resume;  // a previous output directory: its settings and sites
  double n = 1000;     // a whole number (checked); double so that -n 1e6 reads
  bool n_given = false;
  int threads = 0, quadrature = EnergyOptions{}.quadrature_degree, subdivision = 0;
  nlohmann::ordered_json given;  // the options given on the command line (or resumed), for report.json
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
                  nlohmann::ordered_json& report) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = int(o.n);
  const std::unique_ptr<ScalarField> paraboloid = make_builtin_field(D == 2 ? "x2y2" : "aniso:1,1,1");
  const ScalarField& g = o.method == "ovt" ? f : *paraboloid;
  Random random(o.seed);
  Points<D> x(D, n);
  for (int i = 0; i < n; ++i) x.col(i) = random_point<D>(domain, random);
  PowerDiagram<D> probe;
  probe.compute(x, Eigen::VectorXd(), domain);
  if (o.method == "ovt" && !is_convex_on<D>(probe, g))
    throw std::runtime_error("--method ovt needs a convex f, and \"" + o.f + "\" is not convex on the domain");
  LloydOptions lloyd;
  lloyd.iterations = o.mesher.lloyd_iterations;
  lloyd.threads = o.threads;
  lloyd.proceed = [] { return interrupt_signal() == 0; };  // Ctrl-C: the last iteration's sites
  const int iterations = ovt_lloyd<D>(x, domain, g, lloyd);
  r.cancelled = interrupt_signal() != 0;
  ovt_power_diagram<D>(x, g, r.sites.positions, r.sites.weights);
  PowerDiagram<D> diagram;
  diagram.compute(r.sites.positions, r.sites.weights, domain);
  report["ovt_energy"] = ovt_energy<D>(diagram, x, g);
  report["lloyd_iterations"] = iterations;
  fit_power_diagram_in_box<D>(r.sites.positions, r.sites.weights, domain.bounding_box());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Diagrams: the probe, one per Lloyd iteration, the final one.
  r.stages.push_back(MeshStage{"lloyd", seconds, 0, 0, 0, 0, iterations + 2});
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

// The files `opd mesh` may write: what a later run in the same directory
// removes if it does not write them again (with those the old report listed).
const std::vector<std::string>& owned_files() {
  static const std::vector<std::string> names = {"sites.csv", "report.json", "cells.vtu", "cells.obj", "cells.off",
                                                 "mesh.svg", "fitted.svg", "fitted.png", "cutaway.svg", "exterior.svg",
                                                 "histograms.svg"};
  return names;
}

// The names an earlier run's report.json in `dir` lists (none if unreadable).
std::vector<std::string> previous_files(const std::string& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir + "/report.json");
  if (!in) return names;
  const nlohmann::json old = nlohmann::json::parse(in, nullptr, false);
  if (old.is_discarded() || !old.is_object() || !old.contains("files") || !old["files"].is_array()) return names;
  for (const auto& name : old["files"])
    if (name.is_string()) {
      const std::string text = name.get<std::string>();
      if (!text.empty() && text.find('/') == std::string::npos && text != "." && text != "..") names.push_back(text);
    }
  return names;
}

template <int D>
int run_mesh(const MeshCommandOptions& o_in, const Domain<D>& domain) {
  MeshCommandOptions o = o_in;
  require_formula_in_dimension("--f", o.f, D);
  if (!o.rho.empty()) require_formula_in_dimension("--rho", o.rho, D);
  const SitesFile given = o.sites.empty() ? SitesFile{} : start_sites<D>(o, domain);
  const int n_requested = !o.sites.empty() && !o.n_given ? int(given.positions.cols()) : int(o.n);
  const std::unique_ptr<ScalarField> f = load_field<D>(o.f, domain);
  const std::unique_ptr<ScalarField> rho = o.rho.empty() ? nullptr : load_field<D>(o.rho, domain);
  if (rho) require_nonzero_density<D>(*rho, o.rho, domain);
  WeightedSites<D> start_sites_value(Points<D>(D, 0), Eigen::VectorXd());
  if (!o.sites.empty()) {
    start_sites_value = WeightedSites<D>(Points<D>(given.positions), given.weights);
    if (start_sites_value.size() != n_requested)
      resize_sites<D>(start_sites_value, n_requested, domain, *f, rho.get(), o.quadrature);
  }
  const int threads = choose_threads(o.threads);
  MesherOptions m = o.mesher;
  m.n_sites = n_requested;
  m.seed = o.seed;
  m.init = parse_init(o.init);
  m.split_axis = o.split == "short" ? SplitAxis::short_axis : o.split == "long" ? SplitAxis::long_axis : SplitAxis::metric_axis;
  m.local.solver = o.solver == "lbfgsb" ? Solver::lbfgsb : o.solver == "projected" ? Solver::projected : Solver::automatic;
  // 0: OpenMP's default, which choose_threads set, with the libraries' per-size caps.
  m.threads = o.threads;
  m.local.energy.quadrature_degree = o.quadrature;
  m.local.energy.subdivision = o.subdivision;
  m = m.resolved(D);  // the caps, for the progress estimate
  m.check();
  make_directory(o.output);
  const std::vector<std::string> earlier = previous_files(o.output);
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };

  InterruptGuard interrupts;
  ProgressDisplay progress(ProgressDisplay::choose(o.quiet), m);
  const MeshProgressCallback report_progress = [&progress](const MeshProgress& p) { return progress.update(p); };

  nlohmann::ordered_json report;
  MeshResult<D> r;
  if (o.method == "opd") {
    r = o.sites.empty() ? optimal_power_diagram<D>(domain, *f, rho.get(), m, report_progress)
                        : optimal_power_diagram<D>(domain, *f, rho.get(), m, start_sites_value, report_progress);
    progress.finish();
  } else {
    run_baseline<D>(o, domain, *f, r, report);
  }
  // Everything reported is a fresh evaluation of the written sites.
  if (r.sites.size() == 0) throw std::runtime_error("interrupted before the first sites existed: nothing written");
  // Interrupted (during the optimization, or since): the run must end at once,
  // so only what the files need (no reference rule, no L1 / L2 errors), and
  // every file written side by side.
  const bool quick = r.cancelled || interrupt_signal() != 0;
  // The diagram of the written sites; then the conforming mesh built from it
  // beside its analysis and the files that need only the analysis (the
  // pictures, the data outputs, sites.csv); then the mesh's files beside the
  // mesh's checks (an error of the analysis, e.g. a bad value of f at a point
  // of the reference rule, writes nothing).
  // A job with no name writes no file.
  MeshAnalysis<D> mesh;
  analysis_diagram<D>(mesh, r.sites.positions, r.sites.weights, domain, o.threads);
  MeshBuildReport built;
  PolytopalMesh<D> polytopes;
  std::vector<FileJob> pictures;
  std::string caption;
  std::vector<std::string> data_files;
  nlohmann::ordered_json data_outputs;
  const auto analysis_and_pictures = [&] {
    finish_analysis<D>(mesh, r.sites.positions, *f, rho.get(), o.quadrature, o.threads, 20, !quick);
    std::ostringstream text;
    text.precision(4);
    text << (o.preset.empty() ? "" : o.preset + ": ") << "f = " << readable(o.f)
         << (o.rho.empty() ? "" : ", rho = " + readable(o.rho)) << ", " << r.sites.size() << " sites, " << o.method
         << ", E = " << mesh.energy.energy
         << (mesh.reference_computed ? "" : " (degree " + std::to_string(o.quadrature) + ", interrupted)");
    caption = text.str();
    pictures = picture_jobs<D>(o.output, mesh, r.sites.positions, domain, MeshFilesOptions{caption, o.svg_sites, o.cell_soup});
    run_file_jobs(pictures, 1);
    data_outputs = write_data_field_outputs<D>(o.output, *f, mesh, r.sites.positions, r.sites.weights, data_files);
    write_sites<D>(o.output + "/sites.csv", r.sites.positions, r.sites.weights);
  };
  // The writing threads: those asked for, else every core (a job only writes
  // and never spins: on a busy core it waits its turn, on an idle one it runs).
  const int writers = o.threads > 0 ? o.threads : std::max(threads, int(std::thread::hardware_concurrency()));
  run_file_jobs({FileJob{"", [&] { polytopes = build_mesh<D>(mesh.diagram, domain, &built); }},
                 FileJob{"", analysis_and_pictures}},
                writers);
  std::vector<std::string> warnings;
  if (mesh.reference_computed)
    if (const std::string w = quadrature_warning(mesh.energy.energy, mesh.energy_error, o.quadrature); !w.empty())
      warnings.push_back(w);
  if (!r.stages.empty() && o.method != "opd") r.stages.back().energy = mesh.objective_energy;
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
  const std::vector<FileJob> mesh_files =
      mesh_file_jobs<D>(o.output, mesh, polytopes, MeshFilesOptions{caption, o.svg_sites, o.cell_soup});
  MeshChecks checks;
  std::vector<FileJob> jobs = mesh_files;
  jobs.push_back(FileJob{"", [&] { checks = check_mesh<D>(polytopes, domain); }});
  run_file_jobs(jobs, writers);
  std::vector<std::string> files = {"sites.csv"};
  for (const FileJob& job : mesh_files) files.push_back(job.name);
  for (const FileJob& job : pictures) files.push_back(job.name);
  files.insert(files.end(), data_files.begin(), data_files.end());
  files.push_back("report.json");
  // What an earlier run here wrote and this one does not: gone, so that the
  // directory holds one run (never a file opd does not own).
  std::set<std::string> stale(owned_files().begin(), owned_files().end());
  stale.insert(earlier.begin(), earlier.end());
  for (const std::string& name : files) stale.erase(name);
  for (const std::string& name : stale) std::remove((o.output + "/" + name).c_str());

  report["dim"] = D;
  report["n_sites"] = r.sites.size();  // fewer than n if cancelled early
  report["n_requested"] = n_requested;
  report["n_empty"] = mesh.energy.n_empty;
  const nlohmann::ordered_json analysis = mesh.json();  // null where not computed
  report["energy"] = analysis["energy"];  // reference rule; stages: the working rule's
  report["energy_quadrature_error"] = analysis["energy_quadrature_error"];
  report["objective_energy"] = mesh.objective_energy;
  if (!mesh.reference_computed)
    report["not_computed"] = "interrupted: the reference energy (energy, energy_quadrature_error, "
                             "reference_quadrature), metrics.l1_error and metrics.l2_error are left out to end at "
                             "once; opd metrics --sites " + o.output + "/sites.csv (with this f, rho and domain) "
                             "computes them";
  // The rule of the cells' "error" in cells.vtu and mesh.svg and of their fits.
  report["cell_error_quadrature"] = mesh.reference_degree;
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
    if (r.from_start && given.positions.cols() != n_requested)
      report["start_resized"] = std::to_string(given.positions.cols()) + " -> " + std::to_string(n_requested);
    if (!o.resume.empty()) report["resumed_from"] = o.resume;
    report["frame_stretch"] = r.frame_stretch;
  }
  report["quadrature"] = o.quadrature;
  if (o.subdivision) report["subdivision"] = o.subdivision;
  report["reference_quadrature"] = analysis["reference_quadrature"];
  report["reference_subdivision"] = analysis["reference_subdivision"];
  if (!data_outputs.is_null()) report[is_image_spec(o.f) ? "image" : "data_mesh"] = data_outputs;
  report["cancelled"] = r.cancelled;
  if (r.cancelled)
    report["cancelled_at"] = std::to_string(r.sites.size()) + " of " + std::to_string(n_requested) + " requested sites";
  nlohmann::ordered_json stages = nlohmann::json::array();
  for (const MeshStage& s : r.stages)
    stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"energy", s.energy},
                      {"accepted", s.accepted}, {"rejected", s.rejected}, {"cut", s.cut}, {"evaluations", s.evaluations}});
  report["stages"] = stages;
  report["total_seconds"] = seconds();
  report["threads"] = threads;
  report["options"] = o.given;
  report["warnings"] = warnings;
  report["version"] = OPD_VERSION;
  nlohmann::ordered_json metrics = analysis;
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
  for (const std::string& w : warnings) std::cerr << "opd mesh: warning: " << w << '\n';
  if (!o.quiet) {
    if (mesh.reference_computed)
      std::cerr << "opd mesh: E = " << mesh.energy.energy << " (degree " << mesh.reference_degree << "; the optimizer's degree "
                << o.quadrature << ": " << mesh.objective_energy << "), ";
    else
      std::cerr << "opd mesh: E = " << mesh.objective_energy << " (the optimizer's degree " << o.quadrature
                << "; the reference energy was not computed: interrupted), ";
    std::cerr << mesh.energy.n_empty << " empty cells, " << seconds() << " s, " << threads
              << (threads == 1 ? " thread" : " threads") << '\n';
    if (r.cancelled)
      std::cerr << "opd mesh: cancelled: the best result so far, " << r.sites.size() << " of " << n_requested
                << " requested sites; continue with: opd mesh --resume " << o.output << " -o DIR\n";
    std::cout << "wrote " << o.output << "/: " << (D == 2 ? "mesh.svg (cells by error), fitted.svg (the fit)"
                                                       : "cutaway.svg, exterior.svg (cells by error)")
              << ", histograms.svg, cells.vtu / boundary.vtu / fit.vtu / mesh.off / mesh.obj / mesh.txt (the conforming mesh), sites.csv, report.json\n";
  }
  // Interrupted: the files are whole; the exit status still says it was a signal.
  const int signal = interrupt_signal();
  return signal ? 128 + signal : 0;
}


// Reads DIR/report.json of an earlier `opd mesh`. Throws naming the file.
nlohmann::json read_report(const std::string& dir) {
  const std::string path = dir + "/report.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read \"" + path + "\": " + std::strerror(errno));
  const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  if (report.is_discarded() || !report.is_object())
    throw std::runtime_error("\"" + path + "\" is not a JSON object (a report.json of opd mesh)");
  for (const char* key : {"f", "rho", "domain"})
    if (!report.contains(key) || !report[key].is_string())
      throw std::runtime_error("\"" + path + "\" has no \"" + key + "\": not a report.json of opd mesh");
  return report;
}

// The directory part of a path ("." for a bare name).
std::string directory_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
}

bool exists(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0;
}

}  // namespace

Action add_mesh_command(CLI::App& app) {
  auto o = std::make_shared<MeshCommandOptions>();
  CLI::App* cmd = app.add_subcommand("mesh", "Optimal power diagram of n sites for a target function f");
  cmd->footer("Files written to DIR: sites.csv, report.json, cells.vtu/.obj/.off, and pictures (mesh.svg, fitted.svg "
              "in 2D; cutaway.svg, exterior.svg in 3D; histograms.svg). Built-in functions: opd fields. "
              "Presets: opd presets.");
  std::vector<std::string> preset_names;
  for (const Preset& p : presets()) preset_names.push_back(p.name);
  const std::string problem = "Problem", sites = "Sites", schedule = "Schedule", output = "Output",
                    performance = "Performance";
  auto option = [&](const std::string& group, const std::string& names, auto& value, const std::string& text,
                    const std::string& metavar) {
    return cmd->add_option(names, value, text)->group(group)->option_text(metavar);
  };
  // Problem
  option(problem, "--preset", o->preset, "one of the paper's figures (list: opd presets); other options override it", "NAME")
      ->check(CLI::IsMember(preset_names));
  option(problem, "--f", o->f, "target function: a formula in x, y (and z in 3D), a built-in (opd fields), image:FILE[,channel=C] (PNG / PGM / PPM) or field:FILE[:NAME] (nodal data of a .msh / .vtu); default aniso100", "EXPR");
  option(problem, "--rho", o->rho, "density, as --f (formula, built-in, image: or field:); default 1", "EXPR");
  option(problem, "--domain", o->domain, std::string("domain; default box:-1,1,-1,1. ") + kDomainHelp, "SPEC");
  option(problem, "--method", o->method, "opd (default), or the baselines ovt | cvt", "NAME")
      ->check(CLI::IsMember({"opd", "ovt", "cvt"}));
  option(problem, "--quadrature", o->quadrature, "quadrature degree of the optimizer's energy; default 4", "DEG")->check(at_least(1));
  option(problem, "--subdivision", o->subdivision, "the optimizer's cell rule on 4^S sub-triangles (8^S sub-tetrahedra), for image: / field: data; default 0", "S")
      ->check(CLI::Range(0, kMaxSubdivision));
  // Sites
  CLI::Option* n_option = option(sites, "-n", o->n, "number of sites (1e6 reads); default 1000; with --sites or --resume the start grows or shrinks to n", "N")
      ->check(count_check());
  option(sites, "--seed", o->seed, "random seed; default 1", "S");
  CLI::Option* init_option = option(sites, "--init", o->init, "initialization: paper (default, batches with insertion) | metric | random", "NAME")
      ->check(CLI::IsMember({"paper", "metric", "random"}));
  CLI::Option* sites_option = option(sites, "--sites", o->sites,
         "start from these sites (CSV x,y[,w] or x,y,z[,w], e.g. a sites.csv); needs --f unless a report.json lies beside it", "FILE")
      ->excludes(init_option);
  option(sites, "--resume", o->resume,
         "continue the run in DIR: its f, rho, domain, options and sites (DIR/report.json, DIR/sites.csv); given options win", "DIR")
      ->excludes(init_option);
  option(sites, "--batches", o->mesher.batches, "initialization batches (the paper's m); default 20", "M")->check(at_least(1));
  option(sites, "--split", o->split, "axis a new site splits its cell across: long (default) | short (the paper's) | metric", "AXIS")
      ->check(CLI::IsMember({"metric", "long", "short"}));
  // Schedule
  option(schedule, "--position-iterations", o->mesher.mcm.position_iterations, "Monte-Carlo iterations moving positions; default 10 in 2D, 0 in 3D", "N")->check(at_least(0));
  option(schedule, "--weight-iterations", o->mesher.mcm.weight_iterations, "Monte-Carlo iterations moving positions and weights; default 10 in 2D, 5 in 3D", "N")->check(at_least(0));
  option(schedule, "--mcm-trials", o->mesher.mcm.trials, "perturbations tried side by side per iteration; default 2 (the paper's: 1)", "N")->check(at_least(1));
  option(schedule, "--max-rejections", o->mesher.mcm.max_rejections, "a Monte-Carlo stage stops after this many rejections in a row; default 3", "N")->check(at_least(1));
  option(schedule, "--mcm-rejection-shrink", o->mesher.mcm.rejection_shrink, "after a rejection the next perturbation is this much smaller; default 0.5 (the paper's: 1)", "X")
      ->check(positive_fraction());
  cmd->add_flag("--cut-losers,!--no-cut-losers", o->mesher.mcm.cut_losers, "stop a trial once another stopped lower (default on)")->group(schedule);
  option(schedule, "--lambda", o->mesher.lambda, "position perturbation, times the cell's short axis; default 0.2", "X")->check(at_least(0));
  option(schedule, "--beta", o->mesher.beta, "weight perturbation, times the short axis squared; default 0.1", "X")->check(at_least(0));
  option(schedule, "--lbfgs-iterations", o->mesher.local.max_iterations, "L-BFGS iterations of a full local search; default 150", "N")->check(at_least(1));
  option(schedule, "--batch-lbfgs-iterations", o->mesher.batch_lbfgs_iterations, "L-BFGS iterations after an intermediate batch; default 30 (0: as --lbfgs-iterations)", "N")->check(at_least(0));
  option(schedule, "--mcm-lbfgs-iterations", o->mesher.mcm.lbfgs_iterations, "L-BFGS iterations of a Monte-Carlo trial; default as --lbfgs-iterations", "N")->check(at_least(0));
  option(schedule, "--mcm-relative-decrease", o->mesher.mcm.relative_decrease, "a trial stops when E fell by less than this fraction over the window; default 3e-4 (0: converge)", "X")->check(at_least(0));
  option(schedule, "--mcm-remaining-decrease", o->mesher.mcm.remaining_fraction, "a trial also stops when the decrease still to come is below this fraction; default 3e-4 in 2D, 1e-3 in 3D (0: off)", "X")->check(at_least(0));
  option(schedule, "--mcm-decrease-window", o->mesher.mcm.decrease_window, "L-BFGS iterations the trials' decrease is measured over; default 10", "N")->check(at_least(1));
  option(schedule, "--solver", o->solver, "local search: auto (default: projected in 2D, lbfgsb in 3D) | projected | lbfgsb", "NAME")
      ->check(CLI::IsMember({"auto", "projected", "lbfgsb"}));
  option(schedule, "--lbfgs-max-move", o->mesher.local.max_move, "projected L-BFGS: a step moves a site at most this many mean spacings; default 1", "X")->check(positive());
  option(schedule, "--lbfgs-history", o->mesher.local.history, "L-BFGS memory (correction pairs); default 10", "N")->check(at_least(1));
  cmd->add_flag("--polish,!--no-polish", o->mesher.polish, "converge the result after the Monte-Carlo stages (default on)")->group(schedule);
  cmd->add_flag("--frame,!--no-frame", o->mesher.metric_frame, "optimize in f's mean metric frame (default on) or in the domain's coordinates")->group(schedule);
  // Output
  option(output, "-o,--output", o->output, "output directory; default opd-out, or opd-PRESET with --preset", "DIR");
  cmd->add_flag("--svg-sites", o->svg_sites, "draw the sites in mesh.svg")->group(output);
  cmd->add_flag("--quiet", o->quiet, "no progress on stderr, no summary")->group(output);
  option(output, "--min-edge", o->min_edge, "2D: collapse mesh edges shorter than this fraction of their cell's diameter, keeping the mesh conforming (for VEM; report.json \"cleanup\")", "F")
      ->check(positive_fraction());
  cmd->add_flag("--cell-soup", o->cell_soup, "also write the per-cell files (cells_soup.vtu, cells.obj, cells.off)")->group(output);
  // Performance
  option(performance, "--threads", o->threads, "threads; default: the cores idle at the start (the result does not depend on it)", "T")->check(at_least(0));
  (void)sites_option;
  (void)n_option;
  return [cmd, o]() -> int {
    if (!*cmd) return 0;
    // The options given, by their long name (or -n): what report.json records and --resume replays.
    for (const CLI::Option* opt : cmd->get_options()) {
      if (opt->count() == 0) continue;
      std::string name = opt->get_name();
      if (name == "--help" || name == "--resume" || name == "--output" || name == "--quiet" || name == "--sites") continue;
      o->given[name] = opt->results();
    }
    o->n_given = cmd->count("-n") > 0;
    nlohmann::json report;
    std::string report_dir = o->resume;
    if (o->resume.empty() && !o->sites.empty() && !cmd->count("--f")) {
      report_dir = directory_of(o->sites);
      if (!exists(report_dir + "/report.json"))
        throw std::runtime_error("--sites " + o->sites + " without --f: say what the sites were optimized for (--f, "
                                 "--rho, --domain), or continue a run with --resume DIR (no report.json beside the file)");
    }
    if (!report_dir.empty()) {
      report = read_report(report_dir);
      if (o->sites.empty()) o->sites = report_dir + "/sites.csv";
      if (!cmd->count("--f")) o->f = report["f"].get<std::string>();
      if (!cmd->count("--rho")) o->rho = report["rho"].get<std::string>() == "1" ? "" : report["rho"].get<std::string>();
      if (!cmd->count("--domain")) o->domain = report["domain"].get<std::string>();
      if (!o->n_given && report.contains("n_requested") && report["n_requested"].is_number_integer() && !o->resume.empty()) {
        o->n = report["n_requested"].get<int>();
        o->n_given = true;
      }
      if (report.contains("method") && report["method"] != "opd")
        throw std::runtime_error(report_dir + "/report.json is of --method " + report["method"].get<std::string>() +
                                 ": only opd runs continue");
      // The earlier run's options, unless given again.
      if (report.contains("options") && report["options"].is_object())
        for (const auto& [name, values] : report["options"].items()) {
          if (name == "-n" || name == "--f" || name == "--rho" || name == "--domain" || name == "--preset" ||
              name == "--init" || name == "--method" || !values.is_array())
            continue;
          CLI::Option* opt = nullptr;
          try {
            opt = cmd->get_option(name);
          } catch (const CLI::OptionNotFound&) {
            continue;  // an option of another version
          }
          if (opt->count() > 0) continue;
          for (const auto& v : values)
            if (v.is_string()) opt->add_result(v.get<std::string>());
          opt->run_callback();
          o->given[name] = values;
        }
    } else if (!o->preset.empty()) {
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
      throw std::runtime_error("--sites and --resume start the opd method only, not --method " + o->method);
    int status = 0;
    with_domain(o->domain, [&](const auto& domain) {
      status = run_mesh<std::decay_t<decltype(domain)>::dimension>(*o, domain);
    });
    return status;
  };
}

}  // namespace opd::app
