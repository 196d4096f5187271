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

std::vector<Option> simulatorOptions() {
  return {
      {"profile", "NAME", "simulator profile: ideal, paper (the default) or realistic (coni sim-config --profile NAME prints it)"},
      {"vehicle", "V.yaml", "the vehicle flown: paper, realistic or a vehicle YAML (default: the profile's; coni vehicle NAME prints one)"},
      {"sim-config", "SIM.yaml", "simulator YAML over the profile (coni sim-config prints every key with its default)"},
      {"set", "KEY=VALUE", "override one key, e.g. --set motion.deck.roll_amplitude_rad=0.1", true},
      {"seed", "N", "seed of every random draw (same seed, same run)"},
      {"v", "MPS", "target speed: motion.speed_mps (circle, s-curve, deck)"},
      {"omega", "RADPS", "target yaw rate: motion.yaw_rate_radps (circle, deck)"},
  };
}

std::vector<ConfigOverride> setOverrides(const Arguments& arguments) {
  std::vector<ConfigOverride> overrides;
  for (const std::string& text : arguments.all("set")) overrides.push_back(parseConfigOverride(text));
  return overrides;
}

namespace {

// The simulator's keys of --set, then the shorthands.
std::vector<ConfigOverride> simulatorOverrides(const Arguments& arguments, std::vector<ConfigOverride> overrides) {
  // The shorthands are checked as numbers here so that their errors name the option.
  // Their range errors name the option too ("--v: motion.speed_mps: must be in [0, 30]").
  if (arguments.has("seed")) overrides.push_back({"seed", std::to_string(arguments.wholeNumber("seed", 0)), "--seed"});
  if (arguments.has("v")) overrides.push_back({"motion.speed_mps", formatNumber(arguments.number("v", 0.0)), "--v"});
  if (arguments.has("omega"))
    overrides.push_back({"motion.yaw_rate_radps", formatNumber(arguments.number("omega", 0.0)), "--omega"});
  if (arguments.has("vehicle") && !arguments.text("vehicle").empty())
    overrides.push_back({"vehicle", yamlQuoted(arguments.text("vehicle")), "--vehicle"});
  return overrides;
}

}  // namespace

sim::SimulatorConfig loadSimulatorConfig(const Arguments& arguments, const std::vector<ConfigOverride>& simulator_set,
                                         const std::string& default_profile, const std::string* sim_config_text) {
  const std::vector<ConfigOverride> overrides = simulatorOverrides(arguments, simulator_set);
  // An empty name would silently mean the default profile, or no file.
  for (const char* option : {"profile", "sim-config", "vehicle"})
    if (arguments.has(option) && arguments.text(option).empty()) {
      std::string message = "--";
      message += option;
      message += ": empty value";
      throw InputError(message);
    }
  if (sim_config_text && arguments.has("sim-config"))
    return sim::loadSimulatorConfigText(arguments.text("profile", default_profile), *sim_config_text, arguments.text("sim-config"),
                                        overrides);
  return sim::loadSimulatorConfig(arguments.text("profile", default_profile), arguments.text("sim-config"), overrides);
}

void requireMotionOptionsRead(const Arguments& arguments, const std::vector<ConfigOverride>& simulator_set,
                              const std::string& motion_type) {
  sim::requireMotionReads(motion_type, simulatorOverrides(arguments, simulator_set));
}

int simConfigCommand(const std::vector<std::string>& argv, std::ostream& out) {
  Arguments arguments("coni sim-config [--profile NAME] [--sim-config SIM.yaml] [--set KEY=VALUE ...]",
                      "Prints the simulator config as YAML with a comment on every key: a profile's (default\n"
                      "'paper', the built-in defaults), with a file and overrides applied over it, after checking it.",
                      {{"profile", "NAME", "ideal, paper (the default) or realistic"},
                       {"vehicle", "V.yaml", "the vehicle flown: paper, realistic or a vehicle YAML (default: the profile's)"},
                       {"sim-config", "SIM.yaml", "simulator YAML to check and print in full"},
                       {"set", "KEY=VALUE", "override one key", true}});
  if (!arguments.parseOrHelp(argv, out)) return 0;
  const std::vector<ConfigOverride> set = setOverrides(arguments);
  sim::SimulatorConfig config = loadSimulatorConfig(arguments, set);
  requireMotionOptionsRead(arguments, set, config.motion.type);
  YamlConfigWriter writer;
  config.visit(writer);
  out << writer.text();
  return 0;
}

int vehicleCommand(const std::vector<std::string>& argv, std::ostream& out) {
  Arguments arguments("coni vehicle [NAME | V.yaml]",
                      "Prints a vehicle description as YAML with a comment on every key and the source of each fact:\n"
                      "a shipped one (paper, the default; realistic) or a file, after checking it (docs/vehicle-description.md).\n"
                      "The printed text is a start for a vehicle of your own (--vehicle FILE).",
                      {});
  arguments.parse(argv);
  if (arguments.helpRequested()) {
    out << arguments.help();
    return 0;
  }
  const std::vector<std::string>& given = arguments.positional();
  if (given.size() > 1)
    throw InputError("coni vehicle: expected at most one vehicle (a name or a file), got " + std::to_string(given.size()));
  out << configAsYaml(vehicles::loadVehicle(given.empty() ? vehicles::kDefaultVehicle : given[0]));
  return 0;
}

}  // namespace coni::cli

namespace coni::cli {

std::vector<Option> controllerOptions() {
  return {
      {"controller", "NAME",
       "controller preset: default (the features of docs/controller.md on) or baseline (the paper's formulation)"},
      {"controller-config", "CONTROLLER.yaml", "controller YAML over the preset (coni controller-config prints every key)"},
  };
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

onboard::OnboardConfig loadControllerConfig(const Arguments& arguments, const std::vector<ConfigOverride>& overrides) {
  return onboard::loadOnboardConfig(arguments.text("controller"), arguments.text("controller-config"), overrides);
}

}  // namespace coni::cli
