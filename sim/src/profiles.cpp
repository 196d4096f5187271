#include "coni/sim/profiles.hpp"

#include <map>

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

}  // namespace coni::sim
