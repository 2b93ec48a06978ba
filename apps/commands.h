// The subcommands of `opd`: each registers its options on the CLI11 app and
// returns the action to run once parsing succeeded.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace opd::app {

using Action = std::function<void()>;

Action add_cells_command(CLI::App& app);
Action add_energy_command(CLI::App& app);
Action add_mesh_command(CLI::App& app);

}  // namespace opd::app
