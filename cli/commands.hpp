#pragma once
// The coni subcommands. Each takes its arguments (after the subcommand's name), writes its
// report to `out`, and returns the exit code; bad input is thrown as InputError (exit 2).
#include <ostream>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::cli {

int modelCheckCommand(const std::vector<std::string>& arguments, std::ostream& out);
int simConfigCommand(const std::vector<std::string>& arguments, std::ostream& out);
int authorCommand(const std::vector<std::string>& arguments, std::ostream& out);
int checkCommand(const std::vector<std::string>& arguments, std::ostream& out);
int flyCommand(const std::vector<std::string>& arguments, std::ostream& out);
int paperTableCommand(const std::vector<std::string>& arguments, std::ostream& out);
int controllerConfigCommand(const std::vector<std::string>& arguments, std::ostream& out);

// Options shared by every subcommand that runs the simulator; its YAML file comes with the
// option named `file_option` ("config", or "sim-config" where --config is the controller's).
std::vector<Option> simulatorOptions(const std::string& file_option = "config");
// The simulator config from its file, then --set, then the shorthands (--seed, --v, --omega).
// With `controller_overrides`, --set keys under "controller." go there instead (prefix removed).
sim::SimulatorConfig loadSimulatorConfig(const Arguments& arguments, const std::string& file_option = "config",
                                         std::vector<ConfigOverride>* controller_overrides = nullptr);

}  // namespace coni::cli
