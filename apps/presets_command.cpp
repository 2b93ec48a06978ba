// `opd presets`: the paper's figures that `opd mesh --preset NAME` reproduces.
#include <cstdio>

#include "commands.h"
#include "opd/builtin_fields.h"
#include "presets.h"

namespace opd::app {

Action add_presets_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("presets", "List the presets of `opd mesh --preset` (the paper's figures)");
  return [cmd]() -> int {
    if (!*cmd) return 0;
    std::printf("%-7s %-15s %-15s %-20s %5s  %s\n", "preset", "f", "rho", "domain", "n", "figure");
    for (const Preset& p : presets())
      std::printf("%-7s %-15s %-15s %-20s %5d  %s\n", p.name.c_str(), p.f.c_str(),
                  p.rho.empty() ? "1" : p.rho.c_str(), p.domain.c_str(), p.n, p.about.c_str());
    return 0;
  };
}

}  // namespace opd::app

namespace opd::app {

Action add_fields_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("fields", "List the built-in functions and densities (--f NAME, --rho NAME)");
  return [cmd]() -> int {
    if (!*cmd) return 0;
    std::printf("%-15s %s\n", "name", "formula (x, y, z; any such formula can be given as --f or --rho)");
    for (const std::string& name : builtin_field_names())
      std::printf("%-15s %s\n", name.c_str(), builtin_formula(name).c_str());
    std::printf("%-15s %s\n", "aniso:a,b,c", "a*x^2+b*y^2+c*z^2 (e.g. aniso:64,1,1)");
    return 0;
  };
}

}  // namespace opd::app
