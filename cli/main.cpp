// coni: the command line. A thin layer over the libraries: parse, call, report.
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "coni/common/error.hpp"
#include "commands.hpp"

namespace {

struct Subcommand {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&, std::ostream&);
};

const Subcommand kSubcommands[] = {
    {"author", "author a relative trajectory from a YAML spec into a reference file", coni::cli::authorCommand},
    {"check", "check a reference file against the controller's limits", coni::cli::checkCommand},
    {"fly", "fly CoNi-MPC in closed loop against a moving target", coni::cli::flyCommand},
    {"sweep", "the paper's (r, v, omega) study: resumable, parallel, sharded; merge, compare, report", coni::cli::sweepCommand},
    {"onboard", "fly CoNi-MPC on a companion computer: a real PX4 quadrotor over MAVLink", coni::cli::onboardCommand},
    {"playback", "write a flight's playback page: one HTML file with 3D view, timeline and plots", coni::cli::playbackCommand},
    {"export", "write a flight as MCAP for Foxglove Studio: frames, scene, paths and time series", coni::cli::exportCommand},
    {"paper-table", "the paper's Table I in simulation, beside its real-world errors", coni::cli::paperTableCommand},
    {"model-check", "check the relative model against the world-frame simulation", coni::cli::modelCheckCommand},
    {"controller-config", "print the controller config (defaults, or a file checked and completed)", coni::cli::controllerConfigCommand},
    {"sim-config", "print the simulator config (defaults, or a file checked and completed)", coni::cli::simConfigCommand},
    {"vehicle", "print a vehicle description (the quadrotor's physical facts and their sources)", coni::cli::vehicleCommand},
    {"vehicle-sim", "the simulator as PX4, the target and the localisation towards a MAVLink link", coni::cli::vehicleSimCommand},
};

void printUsage(std::ostream& out) {
  out << "usage: coni SUBCOMMAND [options]    (coni SUBCOMMAND --help for its options)\n\n"
         "CoNi-MPC toolkit: a quadrotor controlled in the non-inertial frame of a moving target.\n\n"
         "subcommands:\n";
  for (const Subcommand& sub : kSubcommands) {
    std::string name = sub.name;
    name.resize(19, ' ');
    out << "  " << name << sub.summary << "\n";
  }
  out << "\nExit codes: 0 success, 1 a check failed, 2 bad input, 3 internal error.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "coni: missing subcommand (see coni --help)\n";
    return 2;
  }
  if (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    printUsage(std::cout);
    return 0;
  }
  const std::string name = argv[1];
  const std::vector<std::string> arguments(argv + 2, argv + argc);
  for (const Subcommand& sub : kSubcommands) {
    if (name != sub.name) continue;
    try {
      return sub.run(arguments, std::cout);
    } catch (const coni::InputError& error) {  // escaped: a message quoting a line break stays one line
      std::cerr << "coni " << name << ": " << coni::escapeControl(error.what()) << "\n";
      return 2;
    } catch (const std::exception& error) {
      std::cerr << "coni " << name << ": internal error: " << coni::escapeControl(error.what()) << "\n";
      return 3;
    }
  }
  std::cerr << "coni: unknown subcommand '" << coni::escapeControl(name) << "' (see coni --help)\n";
  return 2;
}
