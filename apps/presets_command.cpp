// `opd presets`: the paper's figures that `opd mesh --preset NAME` reproduces.
#include <cstdio>

#include "commands.h"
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
