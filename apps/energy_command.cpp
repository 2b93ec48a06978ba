// `opd energy`: the OPD energy (and gradient) of given weighted sites, as JSON.
#include <iostream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "atomic_file.h"
#include "data_field_outputs.h"
#include "commands.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "opd/reference_energy.h"
#include "sites_csv.h"

namespace opd::app {
namespace {

struct EnergyCommandOptions {
  SitesInput input;
  std::string gradient;
  int quadrature = EnergyOptions{}.quadrature_degree;
  int threads = 0;
};

template <int D>
void run_energy(const EnergyCommandOptions& o, const SitesFile& file, const Domain<D>& domain) {
  const std::unique_ptr<ScalarField> f = load_field<D>(o.input.f, domain);
  const std::unique_ptr<ScalarField> rho = o.input.rho.empty() ? nullptr : load_field<D>(o.input.rho, domain);
  EnergyOptions options;
  options.quadrature_degree = o.quadrature;
  options.threads = o.threads;
  const Points<D> sites = file.positions;
  // The diagram opd_energy and `opd mesh`'s report use, bit for bit.
  PowerDiagram<D> diagram;
  diagram.compute(sites, file.weights, domain, DiagramOptions{o.threads});
  EnergyResult<D> r;
  EnergyEvaluator<D>().evaluate(diagram, sites, *f, rho.get(), options, r);
  const ReferenceEnergy<D> reference = reference_energy<D>(diagram, sites, *f, rho.get(), o.threads, o.quadrature);
  nlohmann::ordered_json out;
  out["energy"] = r.energy;  // with --quadrature, as the gradient
  out["reference_energy"] = reference.cells.energy;
  out["reference_error"] = reference.error;
  out["reference_quadrature"] = reference.degree;
  out["reference_subdivision"] = reference.subdivision;
  out["n_cells"] = r.n_cells;
  out["n_empty"] = r.n_empty;
  out["gradient_norm"] = r.gradient_norm();
  out["dim"] = D;
  out["f"] = o.input.f;
  out["rho"] = o.input.rho.empty() ? "1" : o.input.rho;
  out["domain"] = o.input.domain;
  out["quadrature"] = o.quadrature;
  if (!o.gradient.empty()) {
    AtomicFile csv(o.gradient);
    std::ostream& s = csv.stream();
    s << "site,gx,gy" << (D == 3 ? ",gz" : "") << ",gw\n";
    for (int i = 0; i < r.n_cells; ++i) {
      s << i;
      for (int a = 0; a < D; ++a) s << ',' << r.position_gradient(a, i);
      s << ',' << r.weight_gradient[i] << '\n';
    }
    csv.commit();
  }
  std::cout << out.dump(2) << '\n';
}

}  // namespace

Action add_energy_command(CLI::App& app) {
  auto o = std::make_shared<EnergyCommandOptions>();
  CLI::App* cmd = app.add_subcommand("energy", "OPD energy and gradient of given weighted sites (JSON)");
  add_sites_input_options(cmd, o->input, true);
  cmd->add_option("--quadrature", o->quadrature, "quadrature degree of the cell rule; default 4")->option_text("DEG")
      ->check(at_least(1));
  cmd->add_option("--gradient", o->gradient, "write dE/dx, dE/dw to this CSV (site,gx,gy[,gz],gw)")->option_text("FILE");
  cmd->add_option("--threads", o->threads, "threads; default: all cores")->option_text("T")->check(at_least(0));
  return [cmd, o] {
    if (!*cmd) return 0;
    with_sites_on_domain(o->input, [&](const SitesFile& sites, const auto& domain) {
      run_energy<std::decay_t<decltype(domain)>::dimension>(*o, sites, domain);
    });
    return 0;
  };
}

}  // namespace opd::app
