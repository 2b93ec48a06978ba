// `opd energy`: the OPD energy (and gradient) of given weighted sites, as JSON.
#include <iostream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "atomic_file.h"
#include "commands.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "sites_csv.h"

namespace opd::app {
namespace {

struct EnergyCommandOptions {
  std::string sites, f, rho, domain, gradient;
  int quadrature = EnergyOptions{}.quadrature_degree;
  int threads = 0;
};

template <int D>
void run_energy(const EnergyCommandOptions& o, const SitesFile& file, const Domain<D>& domain) {
  const std::unique_ptr<ScalarField> f = make_field(o.f);
  const std::unique_ptr<ScalarField> rho = o.rho.empty() ? nullptr : make_field(o.rho);
  EnergyOptions options;
  options.quadrature_degree = o.quadrature;
  options.threads = o.threads;
  const Points<D> sites = file.positions;
  const EnergyResult<D> r = opd_energy<D>(sites, file.weights, domain, *f, rho.get(), options);
  nlohmann::ordered_json out;
  out["energy"] = r.energy;
  out["n_cells"] = r.n_cells;
  out["n_empty"] = r.n_empty;
  out["gradient_norm"] = r.gradient_norm();
  out["dim"] = D;
  out["f"] = o.f;
  out["rho"] = o.rho.empty() ? "1" : o.rho;
  out["domain"] = o.domain;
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
  cmd->add_option("--sites", o->sites, "Sites CSV, header x,y[,w] or x,y,z[,w]")->required();
  cmd->add_option("--f", o->f, "Target function: a formula in x, y, z or a built-in name")->required();
  cmd->add_option("--rho", o->rho, "Density (formula or built-in); default 1");
  cmd->add_option("--domain", o->domain,
                  "box:x0,x1,y0,y1[,z0,z1] | disk:cx,cy,r[,segments] | ball:cx,cy,cz,r[,level]")
      ->required();
  cmd->add_option("--quadrature", o->quadrature, "Quadrature degree of the cell rule")
      ->check(at_least(1));
  cmd->add_option("--gradient", o->gradient, "Write dE/dx, dE/dw to this CSV (site,gx,gy[,gz],gw)");
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->check(at_least(0));
  return [cmd, o] {
    if (!*cmd) return 0;
    const SitesFile sites = read_sites_csv(o->sites);
    require_same_dimension(sites, o->domain);
    with_domain(o->domain, [&](const auto& domain) {
      run_energy<std::decay_t<decltype(domain)>::dimension>(*o, sites, domain);
    });
    return 0;
  };
}

}  // namespace opd::app
