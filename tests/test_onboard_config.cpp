// The onboard controller's config composition (onboard/): today's YAML keys, presets, then a
// file, then overrides, and bad keys and values refused by name. Nothing here needs the
// simulator, so the cross builds run it too (coni_controller_tests).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/onboard/onboard_config.hpp"

namespace coni::onboard {
namespace {

TEST(OnboardConfig, TodaysControllerYamlKeysStayValid) {
  // A controller YAML as it was before the composition: the MPC's keys at the top level.
  const std::string yaml =
      "solver: sqp\nhorizon_s: 1.5\nweights:\n  position: [400, 400, 300]\n  rate_z: 5\nfeedforward: false\n";
  OnboardConfig config;
  YamlConfigReader reader = YamlConfigReader::fromString(yaml, "old.yaml");
  config.visit(reader);
  reader.finish();
  EXPECT_EQ(config.mpc.solver, "sqp");
  EXPECT_EQ(config.mpc.horizon_s, 1.5);
  EXPECT_EQ(config.mpc.weights.position.z(), 300.0);
  EXPECT_EQ(config.mpc.weights.rate_z, 5.0);
  EXPECT_FALSE(config.mpc.feedforward);
  EXPECT_TRUE(config.estimator.enabled);  // what the file does not say keeps the default
}

TEST(OnboardConfig, PresetsThenFileThenOverrides) {
  const OnboardConfig defaults = controllerPreset("default");
  EXPECT_TRUE(defaults.estimator.enabled);
  EXPECT_TRUE(defaults.mpc.feedforward);
  EXPECT_TRUE(defaults.beta.fromFrameFilter());
  const OnboardConfig baseline = controllerPreset("baseline");
  EXPECT_FALSE(baseline.estimator.enabled);
  EXPECT_FALSE(baseline.mpc.feedforward);
  EXPECT_FALSE(baseline.mpc.vz_bound.enabled);
  EXPECT_EQ(baseline.beta.source, "imu");
  // The paper's loop is the baseline preset, key for key, and differs from the defaults in
  // exactly the switches the preset names.
  EXPECT_EQ(configAsYaml(OnboardConfig::paperLoop()), configAsYaml(baseline));
  OnboardConfig switched;
  switched.mpc.feedforward = false;
  switched.mpc.vz_bound.enabled = false;
  switched.estimator.enabled = false;
  switched.beta.source = "imu";
  switched.model.rotor_drag = false;
  EXPECT_EQ(configAsYaml(switched), configAsYaml(baseline));
  // The default preset is the built-in defaults: its YAML sets no key.
  EXPECT_EQ(configAsYaml(defaults), configAsYaml(OnboardConfig{}));
  YamlConfigReader preset = YamlConfigReader::fromString(controllerPresetYaml("default"), "default");
  OnboardConfig read;
  read.visit(preset);
  preset.finish();
  EXPECT_TRUE(preset.keysRead().empty());
  // Overrides as --set controller.KEY=VALUE gives them (the prefix removed).
  const OnboardConfig set = loadOnboardConfig("baseline", "", {{"estimator.enabled", "true"},
                                                               {"estimator.gate_probability", "0.999"},
                                                               {"vz_bound.max_mps", "0.4"},
                                                               {"weights.thrust", "2"}});
  EXPECT_TRUE(set.estimator.enabled);
  EXPECT_EQ(set.estimator.filter.gate_probability, 0.999);
  EXPECT_EQ(set.mpc.vz_bound.max_mps, 0.4);
  EXPECT_EQ(set.mpc.weights.thrust, 2.0);
  EXPECT_FALSE(set.mpc.feedforward);  // the preset's, under the overrides
}

TEST(OnboardConfig, BadKeysAndValuesAreRefusedNamingThem) {
  auto message = [](const std::vector<ConfigOverride>& overrides) {
    try {
      loadOnboardConfig("", "", overrides);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message({{"estimator.enabld", "true"}}).find("estimator.enabld"), std::string::npos);
  EXPECT_NE(message({{"beta.source", "guess"}}).find("beta.source"), std::string::npos);
  EXPECT_NE(message({{"estimator.gate_probability", "0.5"}}).find("estimator.gate_probability"), std::string::npos);
  EXPECT_NE(message({{"vz_bound.max_mps", "-1"}}).find("vz_bound.max_mps"), std::string::npos);
  EXPECT_THROW(controllerPreset("heroic"), InputError);
}

// A controller-only build (CONI_CONTROLLER_ONLY: the cross builds) has no Ipopt backend: asking
// for it is the user's error, refused by name when the config is loaded, never a step's failure.
TEST(OnboardConfig, TheIpoptSolverIsRefusedByNameExactlyWhereItIsNotBuilt) {
  std::string outcome = "accepted";
  try {
    loadOnboardConfig("", "", {{"solver", "ipopt"}});
  } catch (const InputError& error) {
    outcome = error.what();
  }
  if (CONI_WITH_IPOPT) {
    EXPECT_EQ(outcome, "accepted");
  } else {
    EXPECT_NE(outcome.find("solver: 'ipopt' is not in this build"), std::string::npos) << outcome;
  }
}

}  // namespace
}  // namespace coni::onboard
