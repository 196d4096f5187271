#pragma once
// The coni subcommands. Each takes its arguments (after the subcommand's name), writes its
// report to `out`, and returns the exit code; bad input is thrown as InputError (exit 2).
#include <ostream>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::cli {

int modelCheckCommand(const std::vector<std::string>& arguments, std::ostream& out);
int simConfigCommand(const std::vector<std::string>& arguments, std::ostream& out);
int authorCommand(const std::vector<std::string>& arguments, std::ostream& out);
int checkCommand(const std::vector<std::string>& arguments, std::ostream& out);
int flyCommand(const std::vector<std::string>& arguments, std::ostream& out);
int paperTableCommand(const std::vector<std::string>& arguments, std::ostream& out);
int sweepCommand(const std::vector<std::string>& arguments, std::ostream& out);
int controllerConfigCommand(const std::vector<std::string>& arguments, std::ostream& out);
int playbackCommand(const std::vector<std::string>& arguments, std::ostream& out);

// Options shared by every subcommand that runs the simulator: --profile, --sim-config, --set, --seed, --v, --omega.
std::vector<Option> simulatorOptions();
// The simulator config from --profile, then --sim-config, then --set, then the shorthands (--seed, --v, --omega).
// With `controller_overrides`, --set keys under "controller." go there instead (prefix removed).
sim::SimulatorConfig loadSimulatorConfig(const Arguments& arguments,
                                         std::vector<ConfigOverride>* controller_overrides = nullptr);
// The controller config from --controller-config and the given overrides.
mpc::ControllerConfig loadControllerConfig(const Arguments& arguments, const std::vector<ConfigOverride>& overrides);

}  // namespace coni::cli
