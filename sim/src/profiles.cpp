#include "coni/sim/profiles.hpp"

#include <map>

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

SimulatorConfig loadSimulatorConfigText(const std::string& profile, const std::string& yaml_text, const std::string& source,
                                        const std::vector<ConfigOverride>& overrides) {
  SimulatorConfig config = loadSimulatorConfig(profile, "", {});
  loadConfigText(yaml_text, source, overrides, config);
  return config;
}

}  // namespace coni::sim
