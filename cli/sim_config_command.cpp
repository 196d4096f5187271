#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/vehicles/vehicle.hpp"
#include "commands.hpp"

namespace coni::cli {

std::string yamlQuoted(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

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

namespace {

// The simulator's keys of --set, then the shorthands.
std::vector<ConfigOverride> simulatorOverrides(const SimulatorOptions& options, std::vector<ConfigOverride> overrides) {
  // Their range errors name the option ("--v: motion.speed_mps: must be in [0, 30]").
  // The keys as the simulator declares them (vehicle is read through a local, so it is named here).
  const sim::SimulatorConfig shape;
  if (options.seed) overrides.push_back({fieldPath(shape, shape.seed), std::to_string(*options.seed), "--seed"});
  if (options.v_mps) overrides.push_back({fieldPath(shape, shape.motion.speed_mps), formatNumber(*options.v_mps), "--v"});
  if (options.omega_radps)
    overrides.push_back({fieldPath(shape, shape.motion.yaw_rate_radps), formatNumber(*options.omega_radps), "--omega"});
  if (options.vehicle && !options.vehicle->empty()) overrides.push_back({"vehicle", yamlQuoted(*options.vehicle), "--vehicle"});
  return overrides;
}

}  // namespace

sim::SimulatorConfig loadSimulatorConfig(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                                         const std::string& default_profile, const std::string* sim_config_text) {
  const std::vector<ConfigOverride> overrides = simulatorOverrides(options, simulator_set);
  // An empty name would silently mean the default profile, or no file.
  const std::pair<const char*, const std::optional<std::string>*> named[] = {
      {"profile", &options.profile}, {"sim-config", &options.sim_config}, {"vehicle", &options.vehicle}};
  for (const auto& [option, value] : named)
    if (*value && (*value)->empty()) {
      std::string message = "--";
      message += option;
      message += ": empty value";
      throw InputError(message);
    }
  const std::string profile = options.profile.value_or(default_profile), file = options.sim_config.value_or("");
  if (sim_config_text && options.sim_config) return sim::loadSimulatorConfigText(profile, *sim_config_text, file, overrides);
  return sim::loadSimulatorConfig(profile, file, overrides);
}

void requireMotionOptionsRead(const SimulatorOptions& options, const std::vector<ConfigOverride>& simulator_set,
                              const std::string& motion_type) {
  sim::requireMotionReads(motion_type, simulatorOverrides(options, simulator_set));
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

std::vector<ConfigOverride> takeControllerOverrides(std::vector<ConfigOverride>& overrides) {
  std::vector<ConfigOverride> controller, rest;
  for (ConfigOverride& o : overrides) {
    if (o.path.rfind("controller.", 0) == 0) {
      o.path.erase(0, std::string("controller.").size());
      controller.push_back(std::move(o));
    } else {
      rest.push_back(std::move(o));
    }
  }
  overrides = std::move(rest);
  return controller;
}

onboard::OnboardConfig loadControllerConfig(const ControllerOptions& options, const std::vector<ConfigOverride>& overrides) {
  return onboard::loadOnboardConfig(options.preset.value_or(""), options.config_file.value_or(""), overrides);
}

}  // namespace coni::cli
