#include "save.h"

#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "atomic_file.h"
#include "mesh_analysis.h"
#include "mesh_files.h"

namespace opd::python {

namespace {

// As `opd mesh` (apps/mesh_command.cpp) does.
void make_directory(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw std::invalid_argument("output \"" + dir + "\" exists and is not a directory");
    return;
  }
  if (mkdir(dir.c_str(), 0777) != 0)
    throw std::invalid_argument("cannot create output directory \"" + dir + "\": " + std::strerror(errno));
}

// The format of `opd mesh`'s sites.csv (apps/mesh_command.cpp, write_sites).
template <int D>
void write_sites(const std::string& path, const Points<D>& sites, const Eigen::VectorXd& weights) {
  app::AtomicFile file(path);
  std::ostream& s = file.stream();
  s << (D == 2 ? "x,y,w\n" : "x,y,z,w\n");
  for (int i = 0; i < sites.cols(); ++i) {
    for (int a = 0; a < D; ++a) s << sites(a, i) << ',';
    s << weights[i] << '\n';
  }
  file.commit();
}

}  // namespace

template <int D>
std::vector<std::string> save_mesh(const std::string& dir, const MeshResult<D>& r, const Domain<D>& domain,
                                   const ScalarField& f, const ScalarField* rho, const SaveInfo& o) {
  make_directory(dir);
  const app::MeshAnalysis<D> mesh = app::analyze_mesh<D>(r.sites.positions, r.sites.weights, domain, f, rho, o.quadrature, o.threads);
  write_sites<D>(dir + "/sites.csv", r.sites.positions, r.sites.weights);
  std::ostringstream caption;
  caption.precision(4);
  caption << "f = " << o.f_caption << (o.rho.empty() ? "" : ", rho = " + o.rho_caption) << ", " << r.sites.size()
          << " sites, " << o.method << ", E = " << mesh.energy.energy;
  // The conforming mesh the files are written from, and its checks, as `opd mesh` does.
  MeshBuildReport built;
  const PolytopalMesh<D> polytopes = build_mesh<D>(mesh.diagram, domain, &built);
  const MeshChecks checks = check_mesh<D>(polytopes, domain);
  std::vector<std::string> files = {"sites.csv"};
  for (const std::string& name : app::write_mesh_files<D>(dir, mesh, polytopes, r.sites.positions, domain,
                                                          app::MeshFilesOptions{caption.str(), o.svg_sites}))
    files.push_back(name);
  files.push_back("report.json");

  // The keys of `opd mesh`'s report.json, in its order.
  nlohmann::ordered_json report;
  report["dim"] = D;
  report["n_sites"] = r.sites.size();
  report["n_empty"] = mesh.energy.n_empty;
  report["energy"] = mesh.energy.energy;
  report["energy_quadrature_error"] = mesh.energy_error;
  report["objective_energy"] = mesh.objective_energy;
  report["f"] = o.f;
  report["rho"] = o.rho.empty() ? "1" : o.rho;
  report["f_evaluation"] = o.f_evaluation;
  if (rho) report["rho_evaluation"] = o.rho_evaluation;
  report["domain"] = o.domain;
  report["seed"] = o.seed;
  report["method"] = o.method;
  report["init"] = r.from_start ? "sites" : init_name(r.init_used);
  if (r.from_start) report["start"] = "python";
  report["frame_stretch"] = r.frame_stretch;
  report["quadrature"] = o.quadrature;
  report["reference_quadrature"] = mesh.reference_degree;
  report["cancelled"] = r.cancelled;
  nlohmann::ordered_json stages = nlohmann::json::array();
  for (const MeshStage& s : r.stages)
    stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"energy", s.energy},
                      {"accepted", s.accepted}, {"rejected", s.rejected}, {"cut", s.cut}, {"evaluations", s.evaluations}});
  report["stages"] = stages;
  report["total_seconds"] = r.total_seconds;
  report["threads"] = o.threads;
  report["version"] = OPD_VERSION;
  report["interface"] = "python";
  nlohmann::ordered_json metrics = mesh.json();
  for (const char* key : {"energy", "energy_quadrature_error", "reference_quadrature", "reference_subdivision",
                          "objective_energy", "n_cells",
                          "n_empty"})
    metrics.erase(key);
  report["metrics"] = metrics;
  report["mesh"] = app::mesh_json(built, checks);
  report["files"] = files;
  app::AtomicFile json(dir + "/report.json");
  json.stream() << report.dump(2) << '\n';
  json.commit();
  return files;
}

template std::vector<std::string> save_mesh<2>(const std::string&, const MeshResult<2>&, const Domain<2>&,
                                               const ScalarField&, const ScalarField*, const SaveInfo&);
template std::vector<std::string> save_mesh<3>(const std::string&, const MeshResult<3>&, const Domain<3>&,
                                               const ScalarField&, const ScalarField*, const SaveInfo&);

}  // namespace opd::python
