// The `opd` command line. Usage errors exit 2, runtime failures exit 1.
#include <exception>
#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"opd: optimal power diagrams, anisotropic polygonal and polyhedral meshes"};
  app.set_version_flag("--version", std::string("opd ") + OPD_VERSION);
  app.require_subcommand(1);
  std::vector<opd::app::Action> actions{opd::app::add_cells_command(app),
                                         opd::app::add_energy_command(app),
                                         opd::app::add_mesh_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message and the usage hint
    return 2;
  }
  try {
    for (const auto& action : actions) action();
  } catch (const std::exception& e) {
    std::cerr << "opd: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
