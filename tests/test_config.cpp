#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "coni/common/config.hpp"
#include "coni/common/files.hpp"
#include "coni/sim/simulator.hpp"

namespace coni {
namespace {

using sim::SimulatorConfig;

SimulatorConfig readText(const std::string& yaml, const std::vector<ConfigOverride>& overrides = {}) {
  SimulatorConfig config;
  YamlConfigReader reader = YamlConfigReader::fromString(yaml, "test.yaml");
  reader.applyOverrides(overrides);
  config.visit(reader);
  reader.finish();
  config.validate();
  return config;
}

std::string errorOf(const std::string& yaml, const std::vector<ConfigOverride>& overrides = {}) {
  try {
    readText(yaml, overrides);
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

TEST(Config, AbsentKeysKeepTheirDefaultsAndPresentOnesAreRead) {
  const SimulatorConfig config = readText("seed: 7\nmotion:\n  type: deck\n  deck: {roll_amplitude_rad: 0.1}\n");
  EXPECT_EQ(config.seed, 7u);
  EXPECT_EQ(config.motion.type, "deck");
  EXPECT_EQ(config.motion.deck.roll_amplitude_rad, 0.1);
  EXPECT_EQ(config.motion.deck.pitch_amplitude_rad, SimulatorConfig{}.motion.deck.pitch_amplitude_rad);
}

TEST(Config, UnknownKeysAreErrorsNamingThePathAndTheKnownKeys) {
  const std::string message = errorOf("motion:\n  type: circle\n  deck: {rol: 1}\n");
  EXPECT_NE(message.find("test.yaml:3"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown key 'motion.deck.rol'"), std::string::npos) << message;
  EXPECT_NE(message.find("roll_amplitude_rad"), std::string::npos) << message;
  EXPECT_NE(errorOf("sed: 3\n").find("unknown key 'sed'"), std::string::npos);
}

TEST(Config, WrongTypesNameFieldAndValue) {
  EXPECT_EQ(errorOf("motion:\n  speed_mps: fast\n"), "test.yaml:2: motion.speed_mps: expected a number, got 'fast'");
  EXPECT_NE(errorOf("seed: -3\n").find("seed: expected a non-negative whole number, got '-3'"), std::string::npos);
  EXPECT_NE(errorOf("initial_position_N_m: [1, 2]\n").find("expected a list of 3 numbers"), std::string::npos);
  EXPECT_NE(errorOf("motion: 3\n").find("motion: expected a map of keys, got '3'"), std::string::npos);
  EXPECT_NE(errorOf("step_s: .nan\n").find("expected a finite number"), std::string::npos);
}

TEST(Config, InvalidValuesNameFieldAndValue) {
  EXPECT_EQ(errorOf("estimate: {position_m: -0.1}\n"), "estimate.position_m: must be in [0, 10], got -0.1");
  EXPECT_NE(errorOf("motion: {type: spiral}\n").find("unknown motion 'spiral'"), std::string::npos);
  EXPECT_NE(errorOf("imu: {rate_hz: 300}\n").find("whole number of steps"), std::string::npos);
}

TEST(Config, AbsurdMagnitudesAreRefusedWithTheirRange) {
  // Issue 13's accepted-but-nonsense and hanging values: each refused, the range named.
  EXPECT_NE(errorOf("step_s: 1e-9\n").find("step_s: must be in [1e-4, 0.01]"), std::string::npos);
  EXPECT_NE(errorOf("motion: {ramp_s: 1e308}\n").find("motion.ramp_s: must be in [0, 600]"), std::string::npos);
  EXPECT_NE(errorOf("imu: {rate_hz: 1e-300}\n").find("imu.rate_hz: must be in [10, 2000]"), std::string::npos);
  EXPECT_NE(errorOf("quadrotor: {mass_kg: 1e308}\n").find("quadrotor.mass_kg: must be in [0.05, 50]"), std::string::npos);
  EXPECT_NE(errorOf("motion: {speed_mps: 1e9}\n").find("motion.speed_mps: must be in [0, 30]"), std::string::npos);
  EXPECT_NE(errorOf("motion: {yaw_rate_radps: 1e9}\n").find("motion.yaw_rate_radps: must be within +-10"), std::string::npos);
  EXPECT_NE(errorOf("motion: {deck: {roll_amplitude_rad: 0.9}}\n").find("within +-0.5 rad"), std::string::npos);
  EXPECT_NE(errorOf("estimate: {rate_hz: 30}\n").find("whole number of steps"), std::string::npos);
  EXPECT_NE(errorOf("contact: {enabled: true, stiffness_N_per_m: 1e5}\nstep_s: 0.01\nimu: {rate_hz: 100}\n").find("contact.stiffness_N_per_m"),
            std::string::npos);
}

TEST(Config, OverridesReachNestedKeysAndCreateSections) {
  const SimulatorConfig config = readText("motion: {type: circle}\n",
                                          {{"motion.speed_mps", "2.5"}, {"motion.deck.heave_amplitude_m", "0.5"},
                                           {"initial_position_N_m", "[-3, 0, 1]"}});
  EXPECT_EQ(config.motion.type, "circle");
  EXPECT_EQ(config.motion.speed_mps, 2.5);
  EXPECT_EQ(config.motion.deck.heave_amplitude_m, 0.5);
  EXPECT_EQ(config.initial_position_N_m, Eigen::Vector3d(-3, 0, 1));
  EXPECT_NE(errorOf("{}", {{"motion.circel", "1"}}).find("unknown key 'motion.circel'"), std::string::npos);
  EXPECT_THROW(parseConfigOverride("novalue"), InputError);
}

TEST(Config, WrittenDefaultsReadBackToTheSameConfig) {
  SimulatorConfig changed;
  changed.seed = 99;
  changed.motion.type = "random";
  changed.motion.random.components = 6;
  changed.estimate.attitude_rad = 0.01;
  changed.initial_position_N_m = {-2.0, 0.5, 1.25};
  YamlConfigWriter writer;
  changed.visit(writer);
  const SimulatorConfig read = readText(writer.text());
  YamlConfigWriter again;
  SimulatorConfig copy = read;
  copy.visit(again);
  EXPECT_EQ(again.text(), writer.text());
  EXPECT_EQ(read.motion.random.components, 6);
}

TEST(Config, MissingFileAndSyntaxErrorsNameTheFile) {
  try {
    YamlConfigReader::fromFile("/nonexistent/coni.yaml");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), "/nonexistent/coni.yaml: cannot open file");
  }
  EXPECT_NE(errorOf("motion: [1,\n").find("YAML syntax error"), std::string::npos);
}

TEST(Files, AtomicWriteReplacesTheFileWhole) {
  const std::string path = ::testing::TempDir() + "coni_atomic.txt";
  writeFileAtomically(path, "first\n");
  writeFileAtomically(path, "second\n");
  std::ifstream in(path);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "second\n");
  std::remove(path.c_str());
  EXPECT_THROW(writeFileAtomically("/nonexistent/dir/out.csv", "x"), InputError);
}

}  // namespace
}  // namespace coni
