#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/vehicles/vehicle.hpp"
#include "commands.hpp"

namespace coni::cli {

void SimulatorOptions::declare(CommandLine& command, bool motion_shorthands, const std::string& profile_help) {
  command.option("--profile", profile, "NAME",
              profile_help.empty() ? "simulator profile: ideal, paper (the default) or realistic (coni sim-config --profile NAME prints it)"
                                   : profile_help);
  command.option("--vehicle", vehicle, "V.yaml",
              "the vehicle flown: paper, realistic or a vehicle YAML (default: the profile's; coni vehicle NAME prints one)");
  command.option("--sim-config", sim_config, "SIM.yaml", "simulator YAML over the profile (coni sim-config prints every key with its default)");
  command.option("--set", set, "KEY=VALUE", "override one key, e.g. --set motion.deck.roll_amplitude_rad=0.1");
  command.option("--seed", seed, "N", "seed of every random draw (same seed, same run)");
  if (!motion_shorthands) return;
  command.option("-v", v_mps, "MPS", "target speed: motion.speed_mps (circle, s-curve, deck)");
  command.option("--omega", omega_radps, "RADPS", "target yaw rate: motion.yaw_rate_radps (circle, deck)");
}

std::vector<ConfigOverride> setOverrides(const std::vector<std::string>& set) {
  std::vector<ConfigOverride> overrides;
  for (const std::string& text : set) overrides.push_back(parseConfigOverride(text));
  return overrides;
}

sim::SimulatorConfig loadSimulatorConfig(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                                         const std::string& default_profile, const std::string* sim_config_text) {
  return sim::loadSimulatorChoice(options, simulator_set, default_profile, sim_config_text);
}

void requireMotionOptionsRead(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                              const std::string& motion_type) {
  sim::requireMotionReads(motion_type, sim::simulatorChoiceOverrides(options, simulator_set));
}

int simConfigCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni sim-config [--profile NAME] [--sim-config SIM.yaml] [--set KEY=VALUE ...]",
                      "Prints the simulator config as YAML with a comment on every key: a profile's (default\n"
                      "'paper', the built-in defaults), with a file and overrides applied over it, after checking it.");
  SimulatorOptions options;
  command.option("--profile", options.profile, "NAME", "ideal, paper (the default) or realistic");
  command.option("--vehicle", options.vehicle, "V.yaml", "the vehicle flown: paper, realistic or a vehicle YAML (default: the profile's)");
  command.option("--sim-config", options.sim_config, "SIM.yaml", "simulator YAML to check and print in full");
  command.option("--set", options.set, "KEY=VALUE", "override one key");
  if (!command.parse(argv, out)) return 0;
  const std::vector<ConfigOverride> set = setOverrides(options.set);
  sim::SimulatorConfig config = loadSimulatorConfig(options, set);
  requireMotionOptionsRead(options, set, config.motion.type);
  YamlConfigWriter writer;
  config.visit(writer);
  out << writer.text();
  return 0;
}

int vehicleCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni vehicle [NAME | V.yaml]",
                      "Prints a vehicle description as YAML with a comment on every key and the source of each fact:\n"
                      "a shipped one (paper, the default; realistic) or a file, after checking it (docs/vehicle-description.md).\n"
                      "The printed text is a start for a vehicle of your own (--vehicle FILE).");
  std::vector<std::string> given;
  command.positionals("NAME", given, "a shipped vehicle (paper, realistic) or a vehicle YAML", "", 0);
  if (!command.parse(argv, out)) return 0;
  if (given.size() > 1)
    throw InputError("expected at most one vehicle (a name or a file), got " + std::to_string(given.size()));
  out << configAsYaml(vehicles::loadVehicle(given.empty() ? vehicles::kDefaultVehicle : given[0]));
  return 0;
}

void ControllerOptions::declare(CommandLine& command) {
  command.option("--controller", preset, "NAME",
              "controller preset: default (the features of docs/controller.md on) or baseline (the paper's formulation)");
  command.option("--controller-config", config_file, "CONTROLLER.yaml", "controller YAML over the preset (coni controller-config prints every key)");
}

onboard::OnboardConfig loadControllerConfig(const ControllerOptions& options, const std::vector<ConfigOverride>& overrides) {
  return onboard::loadOnboardConfig(options.preset.value_or(""), options.config_file.value_or(""), overrides);
}

}  // namespace coni::cli
