#include "coni/sim/profiles.hpp"

#include <map>

#include "coni/common/error.hpp"
#include "coni/sim/target_motion.hpp"
#include "profile_texts.hpp"  // generated from sim/profiles/*.yaml by CMake

namespace coni::sim {

const std::vector<std::string>& simulatorProfileNames() {
  static const std::vector<std::string> names = {"ideal", "paper", "realistic"};
  return names;
}

const std::string& simulatorProfileYaml(const std::string& name) {
  static const std::map<std::string, std::string> texts = {
      {"ideal", kProfileIdeal}, {"paper", kProfilePaper}, {"realistic", kProfileRealistic}};
  const auto it = texts.find(name);
  if (it == texts.end()) throw InputError("--profile: unknown profile '" + name + "' (known: ideal, paper, realistic)");
  return it->second;
}

SimulatorConfig loadSimulatorConfig(const std::string& profile, const std::string& path,
                                    const std::vector<ConfigOverride>& overrides) {
  const std::string name = profile.empty() ? kDefaultSimulatorProfile : profile;
  return loadOverPreset<SimulatorConfig>(simulatorProfileYaml(name), "profile '" + name + "'", path, overrides);
}

std::string motionKeyNotRead(const std::string& type, const std::vector<std::string>& keys, const std::string& prefix) {
  const std::string motion = prefix + "motion.";
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string& key = keys[i];
    if (key.rfind(motion, 0) != 0) continue;
    // A section with keys read under it is named by them ("motion.deck.roll_period_s").
    if (i + 1 < keys.size() && keys[i + 1].rfind(key + ".", 0) == 0) continue;
    if (!motionReads(type, key.substr(motion.size()))) return key;
  }
  return "";
}

void requireMotionReads(const std::string& type, const std::vector<ConfigOverride>& overrides) {
  // The keys the overrides set, a map value's each: read by a visit of a scratch config
  // (their values were checked when the real config was loaded).
  YamlConfigReader reader = YamlConfigReader::fromString("{}", "--set");
  reader.applyOverrides(overrides);
  SimulatorConfig scratch;
  scratch.visit(reader);
  const std::string key = motionKeyNotRead(type, reader.keysRead());
  if (!key.empty())
    throw InputError(reader.placeMessage(key + ": not used by motion '" + type + "' (it reads " + motionKeysRead(type) + ")"));
}

SimulatorConfig loadSimulatorConfigText(const std::string& profile, const std::string& yaml_text, const std::string& source,
                                        const std::vector<ConfigOverride>& overrides) {
  SimulatorConfig config = loadSimulatorConfig(profile, "", {});
  loadConfigText(yaml_text, source, overrides, config);
  return config;
}

std::vector<ConfigOverride> simulatorChoiceOverrides(const SimulatorChoice& choice, std::vector<ConfigOverride> overrides) {
  // Their range errors name the option ("--v: motion.speed_mps: must be in [0, 30]").
  // The keys as the simulator declares them (vehicle is read through a local, so it is named here).
  const SimulatorConfig shape;
  if (choice.seed) overrides.push_back({fieldPath(shape, shape.seed), std::to_string(*choice.seed), "--seed"});
  if (choice.v_mps) overrides.push_back({fieldPath(shape, shape.motion.speed_mps), formatNumber(*choice.v_mps), "--v"});
  if (choice.omega_radps)
    overrides.push_back({fieldPath(shape, shape.motion.yaw_rate_radps), formatNumber(*choice.omega_radps), "--omega"});
  if (choice.vehicle && !choice.vehicle->empty()) overrides.push_back({"vehicle", yamlQuoted(*choice.vehicle), "--vehicle"});
  return overrides;
}

SimulatorConfig loadSimulatorChoice(const SimulatorChoice& choice, const std::vector<ConfigOverride>& simulator_set,
                                    const std::string& default_profile, const std::string* sim_config_text) {
  const std::vector<ConfigOverride> overrides = simulatorChoiceOverrides(choice, simulator_set);
  // An empty name would silently mean the default profile, or no file.
  const std::pair<const char*, const std::optional<std::string>*> named[] = {
      {"profile", &choice.profile}, {"sim-config", &choice.sim_config}, {"vehicle", &choice.vehicle}};
  for (const auto& [option, value] : named)
    if (*value && (*value)->empty()) {
      std::string message = "--";
      message += option;
      message += ": empty value";
      throw InputError(message);
    }
  const std::string profile = choice.profile.value_or(default_profile), file = choice.sim_config.value_or("");
  if (sim_config_text && choice.sim_config) return loadSimulatorConfigText(profile, *sim_config_text, file, overrides);
  return loadSimulatorConfig(profile, file, overrides);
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

}  // namespace coni::sim
