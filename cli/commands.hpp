#pragma once
// The coni subcommands. Each takes its arguments (after the subcommand's name), writes its
// report to `out`, and returns the exit code; bad input is thrown as InputError (exit 2).
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/profiles.hpp"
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
int exportCommand(const std::vector<std::string>& arguments, std::ostream& out);
int vehicleCommand(const std::vector<std::string>& arguments, std::ostream& out);
int onboardCommand(const std::vector<std::string>& arguments, std::ostream& out);
int vehicleSimCommand(const std::vector<std::string>& arguments, std::ostream& out);

// The options of every subcommand that runs the simulator, declared once here.
// The choice's fields (profile, vehicle, sim_config, seed, v_mps, omega_radps) are the options'.
struct SimulatorOptions : sim::SimulatorChoice {
  std::vector<std::string> set;  // every --set KEY=VALUE, in order
  // Declares --profile, --vehicle, --sim-config, --set, --seed, and --v and --omega unless
  // `motion_shorthands` is false; `profile_help` replaces --profile's help.
  void declare(CommandLine& command, bool motion_shorthands = true, const std::string& profile_help = "");
};
// Every --set KEY=VALUE, parsed, in order.
std::vector<ConfigOverride> setOverrides(const std::vector<std::string>& set);
// The simulator config from --profile, then --sim-config, then `simulator_set` (the --set keys
// that are the simulator's: a command that flies a controller too sorts them first with
// takeControllerOverrides), then the shorthands (--seed, --v, --omega, --vehicle).
// Without --profile, `default_profile` (empty: the simulator's default, paper). A command that
// loads it for several profiles passes the --sim-config file's bytes, read once, as
// `sim_config_text` (a pipe gives them once).
sim::SimulatorConfig loadSimulatorConfig(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                                         const std::string& default_profile = "", const std::string* sim_config_text = nullptr);
// Refuses a motion key given on the command line (--v, --omega, --set motion.* among
// `simulator_set`) that a motion of `motion_type` does not read (sim::requireMotionReads),
// naming the option and the motion.
void requireMotionOptionsRead(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                              const std::string& motion_type);
// The controller options: --controller NAME (a preset: default, baseline) and --controller-config FILE.
struct ControllerOptions {
  std::optional<std::string> preset, config_file;
  void declare(CommandLine& command);
};
using sim::takeControllerOverrides;  // the "controller." keys of --set
// The controller config from --controller (the preset), then --controller-config, then the given overrides.
onboard::OnboardConfig loadControllerConfig(const ControllerOptions& options, const std::vector<ConfigOverride>& overrides);

}  // namespace coni::cli
