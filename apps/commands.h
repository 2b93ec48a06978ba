// The subcommands of `opd`: each registers its options on the CLI11 app and
// returns the action to run once parsing succeeded.
#pragma once

#include <functional>

#include <string>
#include <type_traits>

#include <CLI/CLI.hpp>

#include "opd/domain_spec.h"
#include "opd/domain.h"
#include "run_checks.h"
#include "sites_csv.h"

namespace opd::app {

// The action returns the exit status (0 also when its command was not the one run).
using Action = std::function<int()>;

Action add_cells_command(CLI::App& app);
Action add_energy_command(CLI::App& app);
Action add_mesh_command(CLI::App& app);
Action add_metrics_command(CLI::App& app);
Action add_presets_command(CLI::App& app);
Action add_fields_command(CLI::App& app);

// Parses a domain spec and calls run(domain) with a Domain2 or a Domain3;
// the body gets D as std::decay_t<decltype(domain)>::dimension.
template <class Run>
void with_domain(const std::string& spec, Run&& run) {
  if (domain_spec_dimension(spec) == 2)
    run(parse_domain<2>(spec));
  else
    run(parse_domain<3>(spec));
}

// Throws if the sites file and the domain spec disagree on the dimension.
void require_same_dimension(const SitesFile& sites, const std::string& spec);

// What `opd cells`, `energy` and `metrics` read: weighted sites on a domain,
// and for the latter two the target function and density.
struct SitesInput {
  std::string sites, f, rho, domain;
};

// The help text of --domain: every spec parse_domain2 / parse_domain3 read.
extern const char* const kDomainHelp;

// Registers --sites and --domain (required) and, with `field`, --f (required) and --rho.
void add_sites_input_options(CLI::App* cmd, SitesInput& input, bool field);

// Reads the sites, checks their dimension against the domain's and calls
// run(sites, domain) as with_domain does; a formula naming z on a 2D domain is an error.
template <class Run>
void with_sites_on_domain(const SitesInput& input, Run&& run) {
  const SitesFile sites = read_sites_csv(input.sites);
  require_same_dimension(sites, input.domain);
  if (!input.f.empty()) require_formula_in_dimension("--f", input.f, sites.dim);
  if (!input.rho.empty()) require_formula_in_dimension("--rho", input.rho, sites.dim);
  with_domain(input.domain, [&](const auto& domain) { run(sites, domain); });
}

// A CLI11 check for a number option: value >= minimum, with a message a user
// reads ("-n: 0 is less than 1"), unlike CLI11's range checks, which print the
// largest double in full.
CLI::Validator at_least(double minimum);
// The same for a number > 0 (inf allowed), and for a factor in (0, 1].
CLI::Validator positive();
// A count: a whole number >= 1 in any number notation ("20000", "1e6").
CLI::Validator count_check();
CLI::Validator positive_fraction();


}  // namespace opd::app
