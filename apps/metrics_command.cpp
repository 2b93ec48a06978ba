// `opd metrics`: the paper's quality measures of given weighted sites (Hessian
// variation, shape ratio, modified area: summaries and histograms), the OPD
// energy and the L1 / L2 errors of the fit, as JSON.
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "atomic_file.h"
#include "data_field_outputs.h"
#include "commands.h"
#include "mesh_analysis.h"
#include "opd/field_factory.h"
#include "sites_csv.h"

namespace opd::app {
namespace {

struct MetricsCommandOptions {
  SitesInput input;
  std::string output;
  int quadrature = EnergyOptions{}.quadrature_degree, threads = 0, bins = 20;
};

template <int D>
void run_metrics(const MetricsCommandOptions& o, const SitesFile& file, const Domain<D>& domain) {
  const std::unique_ptr<ScalarField> f = load_field<D>(o.input.f, domain);
  const std::unique_ptr<ScalarField> rho = o.input.rho.empty() ? nullptr : load_field<D>(o.input.rho, domain);
  const Points<D> sites = file.positions;
  const MeshAnalysis<D> mesh =
      analyze_mesh<D>(sites, file.weights, domain, *f, rho.get(), o.quadrature, o.threads, o.bins);
  nlohmann::ordered_json out;
  out["dim"] = D;
  out["f"] = o.input.f;
  out["rho"] = o.input.rho.empty() ? "1" : o.input.rho;
  out["domain"] = o.input.domain;
  out["quadrature"] = o.quadrature;
  out["histogram_bins"] = o.bins;
  out.update(mesh.json());
  if (o.output.empty()) {
    std::cout << out.dump(2) << '\n';
  } else {
    AtomicFile json(o.output);
    json.stream() << out.dump(2) << '\n';
    json.commit();
  }
}

}  // namespace

Action add_metrics_command(CLI::App& app) {
  auto o = std::make_shared<MetricsCommandOptions>();
  CLI::App* cmd = app.add_subcommand("metrics", "Quality measures and histograms of given weighted sites (JSON)");
  add_sites_input_options(cmd, o->input, true);
  cmd->add_option("--quadrature", o->quadrature, "quadrature degree of the cell rule; default 4")->option_text("DEG")->check(at_least(1));
  cmd->add_option("--bins", o->bins, "histogram bins; default 20")->check(at_least(1))->option_text("B");
  cmd->add_option("-o,--output", o->output, "write the JSON to this file; default standard output")->option_text("FILE");
  cmd->add_option("--threads", o->threads, "threads; default: all cores")->option_text("T")->check(at_least(0));
  return [cmd, o]() -> int {
    if (!*cmd) return 0;
    with_sites_on_domain(o->input, [&](const SitesFile& sites, const auto& domain) {
      run_metrics<std::decay_t<decltype(domain)>::dimension>(*o, sites, domain);
    });
    return 0;
  };
}

}  // namespace opd::app
