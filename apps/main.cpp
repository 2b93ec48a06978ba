// The `opd` command line. Usage errors exit 2 (a one-line message and the
// usage of the command concerned); runtime failures exit 1; an interrupted
// `opd mesh` writes its best result, then exits 128 + the signal.
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "commands.h"
#include "help_format.h"

namespace {

const std::map<std::string, std::string>& synopses() {
  static const std::map<std::string, std::string> s = {
      {"mesh",
       "opd mesh [--preset NAME] [--f EXPR] [--rho EXPR] [--domain SPEC] [-n N] [--seed S] "
       "[--method opd|ovt|cvt] [--quadrature DEG] [--threads T] [--quiet] [-o DIR] ..."},
      {"cells", "opd cells --sites FILE --domain SPEC [-o FILE] [--threads T]"},
      {"energy", "opd energy --sites FILE --f EXPR [--rho EXPR] --domain SPEC [--quadrature DEG] [--gradient FILE]"},
      {"metrics", "opd metrics --sites FILE --f EXPR [--rho EXPR] --domain SPEC [--bins B] [-o FILE]"},
      {"presets", "opd presets"},
      {"fields", "opd fields"},
  };
  return s;
}

// The subcommand named on the command line (the first argument that is one).
std::string command_of(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (synopses().count(argv[i])) return argv[i];
  return "";
}

}  // namespace

// OpenMP's waiting threads spin by default (libgomp: OMP_WAIT_POLICY unset
// means spin for a while, then sleep), which on a machine whose cores are busy
// takes the cores the working threads need: 8-16x slower runs (issue 32).
// libgomp reads the variable when it is loaded, before main, so setting it
// here is too late for this process: run the binary again, once, with
// OMP_WAIT_POLICY=PASSIVE when the user did not set it. OPD_REEXEC guards
// against a loop; if the exec fails this process goes on as it is.
static void make_waiting_threads_sleep(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("OPD_REEXEC")) return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0 || setenv("OPD_REEXEC", "1", 1) != 0) return;
  execv("/proc/self/exe", argv);
  unsetenv("OMP_WAIT_POLICY");  // exec failed (no /proc): carry on
}

int main(int argc, char** argv) {
  make_waiting_threads_sleep(argv);
  CLI::App app{"opd: optimal power diagrams, anisotropic polygonal and polyhedral meshes"};
  app.formatter(std::make_shared<opd::app::PlainFormatter>());
  app.set_version_flag("--version", std::string("opd ") + OPD_VERSION);
  app.require_subcommand(1);
  std::vector<opd::app::Action> actions{opd::app::add_mesh_command(app), opd::app::add_cells_command(app),
                                         opd::app::add_energy_command(app), opd::app::add_metrics_command(app),
                                         opd::app::add_presets_command(app), opd::app::add_fields_command(app)};
  // CLI11 would call an unknown command a missing one.
  if (argc > 1 && argv[1][0] != '-' && !synopses().count(argv[1])) {
    std::cerr << "opd: unknown command \"" << argv[1] << "\"\n"
              << "usage: opd mesh|cells|energy|metrics|presets|fields [OPTIONS]  (opd --help for more)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string command = command_of(argc, argv);
    std::cerr << "opd" << (command.empty() ? "" : " " + command) << ": " << e.what() << '\n';
    if (command.empty()) {
      std::cerr << "usage: opd mesh|cells|energy|metrics|presets|fields [OPTIONS]  (opd --help for more)\n";
    } else {
      std::cerr << "usage: " << synopses().at(command) << "\n       (opd " << command << " --help for all options)\n";
    }
    return 2;
  }
  try {
    for (const auto& action : actions)
      if (const int status = action()) return status;
  } catch (const std::exception& e) {
    std::cerr << "opd: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
