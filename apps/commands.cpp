// Helpers shared by the subcommands (commands.h).
#include "commands.h"

#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "opd/domain_spec.h"
#include "opd/parse_number.h"

namespace opd::app {

namespace {

// A CLI11 check that the text is a number v with accept(v); else the message
// "TEXT " + complaint.
CLI::Validator number_check(std::function<bool(double)> accept, const std::string& complaint,
                            const std::string& name) {
  return CLI::Validator(
      [accept, complaint](std::string& text) -> std::string {
        const std::optional<double> v = parse_finite_double(text);
        if (!v) return "\"" + text + "\" is not a number";
        return accept(*v) ? "" : text + " " + complaint;
      },
      name);
}

}  // namespace

CLI::Validator at_least(double minimum) {
  std::ostringstream bound;
  bound << minimum;
  return number_check([minimum](double v) { return v >= minimum; }, "is less than " + bound.str(), ">= " + bound.str());
}

CLI::Validator count_check() {
  return number_check([](double v) { return v >= 1 && v <= 2147483647.0 && v == std::floor(v); },
                      "is not a whole number >= 1 (1e6 is fine)", "count");
}

CLI::Validator positive() {
  return number_check([](double v) { return v > 0; }, "is not > 0", "> 0");
}

CLI::Validator positive_fraction() {
  return number_check([](double v) { return v > 0 && v <= 1; }, "is not in (0, 1]", "in (0, 1]");
}

const char* const kDomainHelp =
    "box:x0,x1,y0,y1[,z0,z1] | disk:cx,cy,r[,segments] | ball:cx,cy,cz,r[,level] | polygon:FILE | mesh:FILE";

void add_sites_input_options(CLI::App* cmd, SitesInput& input, bool field) {
  cmd->add_option("--sites", input.sites, "sites CSV, header x,y[,w] or x,y,z[,w] (required)")->required()->option_text("FILE");
  if (field) {
    cmd->add_option("--f", input.f, "target function: a formula in x, y, z or a built-in name (opd fields; required)")->required()->option_text("EXPR");
    cmd->add_option("--rho", input.rho, "density, a formula or a built-in; default 1")->option_text("EXPR");
  }
  cmd->add_option("--domain", input.domain, std::string("domain (required): ") + kDomainHelp)->required()->option_text("SPEC");
}

void require_same_dimension(const SitesFile& sites, const std::string& spec) {
  const int dim = domain_spec_dimension(spec);
  if (dim != sites.dim)
    throw std::runtime_error("the sites are " + std::to_string(sites.dim) + "D but domain \"" + spec + "\" is " +
                             std::to_string(dim) + "D");
}

}  // namespace opd::app
