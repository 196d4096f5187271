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
struct SimulatorOptions {
  std::optional<std::string> profile, vehicle, sim_config;
  std::vector<std::string> set;  // every --set KEY=VALUE, in order
  std::optional<std::uint64_t> seed;
  std::optional<double> v_mps, omega_radps;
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
// A YAML double-quoted scalar, for an override's value: a path stays one string whatever it
// holds (': ', '#', quotes).
std::string yamlQuoted(const std::string& text);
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
// Moves the keys under "controller." out of `overrides` and returns them, the prefix removed: the
// caller that flies both configs decides which --set key is whose.
std::vector<ConfigOverride> takeControllerOverrides(std::vector<ConfigOverride>& overrides);
// The controller config from --controller (the preset), then --controller-config, then the given overrides.
onboard::OnboardConfig loadControllerConfig(const ControllerOptions& options, const std::vector<ConfigOverride>& overrides);

}  // namespace coni::cli
