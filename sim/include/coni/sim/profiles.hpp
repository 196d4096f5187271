#pragma once
// Simulator profiles: documented YAML presets over SimulatorConfig (sim/profiles/*.yaml,
// built into the library so that an installed coni needs no source tree).
#include <cstdint>
#include <optional>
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

// The simulator as a flying command chooses it (coni fly's options, the Python module's
// arguments): a profile, a file over it, then the --set keys, then these shorthands, each
// named in errors as the command line's option (--seed, --v, --omega, --vehicle).
struct SimulatorChoice {
  std::optional<std::string> profile, vehicle, sim_config;
  std::optional<std::uint64_t> seed;
  std::optional<double> v_mps, omega_radps;
};
// The simulator's --set keys (`simulator_set`), then the choice's shorthands as overrides.
std::vector<ConfigOverride> simulatorChoiceOverrides(const SimulatorChoice& choice, std::vector<ConfigOverride> simulator_set);
// The simulator config of `choice` (without a profile, `default_profile`; empty: the default,
// paper), with `simulator_set` and the shorthands over it. A caller that loads it for several
// profiles passes the file's bytes, read once, as `sim_config_text` (a pipe gives them once).
// An empty profile, file or vehicle name is an InputError ("--profile: empty value").
SimulatorConfig loadSimulatorChoice(const SimulatorChoice& choice, const std::vector<ConfigOverride>& simulator_set,
                                    const std::string& default_profile = "", const std::string* sim_config_text = nullptr);
// Moves the keys under "controller." out of `overrides` and returns them, the prefix removed: a
// caller that flies both configs decides so which --set key is whose.
std::vector<ConfigOverride> takeControllerOverrides(std::vector<ConfigOverride>& overrides);
// Throws InputError, one line naming the option (or --set key), the key and the motion, for a
// key below motion. that `overrides` set and a motion of `type` does not read (motionReads):
// it would change nothing, and the reports would echo it as flown. Keys from files are not
// checked: `coni sim-config` writes every key, for every motion.
void requireMotionReads(const std::string& type, const std::vector<ConfigOverride>& overrides);
// The first of `keys` (YamlConfigReader::keysRead(), sorted) below `prefix` + "motion." that
// a motion of `type` does not read, a section named by its first key read; empty: none.
std::string motionKeyNotRead(const std::string& type, const std::vector<std::string>& keys, const std::string& prefix = "");

}  // namespace coni::sim
