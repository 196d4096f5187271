#pragma once
// Simulator profiles: documented YAML presets over SimulatorConfig (sim/profiles/*.yaml,
// built into the library so that an installed coni needs no source tree).
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

inline constexpr const char* kDefaultSimulatorProfile = "paper";
const std::vector<std::string>& simulatorProfileNames();  // ideal, paper, realistic
// The profile's YAML text; throws InputError naming the known profiles for an unknown one.
const std::string& simulatorProfileYaml(const std::string& name);

// The profile (empty: the default, "paper"), then the YAML file at `path` (empty: none), then
// the overrides, each over the last; unknown keys and invalid values are InputErrors naming
// their source.
SimulatorConfig loadSimulatorConfig(const std::string& profile, const std::string& path,
                                    const std::vector<ConfigOverride>& overrides);
// The same with the file's YAML already read (`source` names it): a file loaded over several
// profiles is read once, so that a pipe gives it to each.
SimulatorConfig loadSimulatorConfigText(const std::string& profile, const std::string& yaml_text, const std::string& source,
                                        const std::vector<ConfigOverride>& overrides);

}  // namespace coni::sim
