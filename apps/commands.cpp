// Helpers shared by the subcommands (commands.h).
#include "commands.h"

#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace opd::app {

CLI::Validator at_least(double minimum) {
  std::ostringstream name;
  name << ">= " << minimum;
  return CLI::Validator(
      [minimum](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return "\"" + text + "\" is not a number";
        if (!(v >= minimum)) {
          std::ostringstream m;
          m << text << " is less than " << minimum;
          return m.str();
        }
        return "";
      },
      name.str());
}

void require_same_dimension(const SitesFile& sites, const std::string& spec) {
  const int dim = domain_spec_dimension(spec);
  if (dim != sites.dim)
    throw std::runtime_error("the sites are " + std::to_string(sites.dim) + "D but domain \"" + spec + "\" is " +
                             std::to_string(dim) + "D");
}

}  // namespace opd::app
