#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "coni/common/config.hpp"
#include "coni/runtime/runtime_config.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/study/sweep_spec.hpp"

namespace coni {
namespace {

using sim::SimulatorConfig;

SimulatorConfig readText(const std::string& yaml, const std::vector<ConfigOverride>& overrides = {}) {
  SimulatorConfig config;
  YamlConfigReader reader = YamlConfigReader::fromString(yaml, "test.yaml");
  reader.applyOverrides(overrides);
  config.visit(reader);
  reader.finish();
  validateConfig(config);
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
  EXPECT_EQ(config.motion.deck.pitch_amplitude_rad, sim::MotionConfig{}.deck.pitch_amplitude_rad);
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
  // A CSV read as YAML is one long scalar: the error names its start and length, on one short line.
  std::string csv = "t,px,py,pz";
  for (int i = 0; i < 500; ++i) {
    csv += ' ';  // piecewise: GCC 12 warns falsely (-Wrestrict) on " " + a temporary string
    csv += std::to_string(i);
    csv += ",1.5,2.5,3.5";
  }
  const std::string long_error = errorOf(csv + "\n");
  EXPECT_NE(long_error.find("got 't,px,py,pz 0,1.5,2.5,3.5"), std::string::npos) << long_error;
  EXPECT_NE(long_error.find("...' (" + std::to_string(csv.size()) + " characters)"), std::string::npos) << long_error;
  EXPECT_LT(long_error.size(), 200u) << long_error;
  EXPECT_NE(errorOf("step_s: .nan\n").find("expected a finite number"), std::string::npos);
}

TEST(Config, InvalidValuesNameFieldAndValue) {
  EXPECT_EQ(errorOf("localisation: {position_m: -0.1}\n"), "localisation.position_m: must be in [0, 10], got -0.1");
  // A section's rule between fields, named under the section's path by the checker.
  EXPECT_EQ(errorOf("delay: {computation_min_s: 0.02, computation_max_s: 0.01}\n"),
            "delay.computation_min_s: must be in [0, computation_max_s], got 0.02");
  EXPECT_NE(errorOf("motion: {type: spiral}\n").find("unknown motion 'spiral'"), std::string::npos);
  EXPECT_NE(errorOf("imu: {rate_hz: 300}\n").find("whole number of steps"), std::string::npos);
}

TEST(Config, AbsurdMagnitudesAreRefusedWithTheirRange) {
  // Issue 13's accepted-but-nonsense and hanging values: each refused, the range named.
  EXPECT_NE(errorOf("step_s: 1e-9\n").find("step_s: must be in [1e-4, 0.01]"), std::string::npos);
  EXPECT_NE(errorOf("motion: {ramp_s: 1e308}\n").find("motion.ramp_s: must be in [0, 600]"), std::string::npos);
  EXPECT_NE(errorOf("imu: {rate_hz: 1e-300}\n").find("imu.rate_hz: must be in [10, 2000]"), std::string::npos);
  EXPECT_NE(errorOf("wind: {gust_sigma_W_mps: [0, 1e308, 0]}\n").find("wind.gust_sigma_W_mps: must be in [0, 10]"), std::string::npos);
  // The vehicle's facts are its description's: the simulator's own section is refused.
  EXPECT_NE(errorOf("quadrotor: {mass_kg: 0.6}\n").find("mass_kg"), std::string::npos);
  EXPECT_NE(errorOf("motion: {speed_mps: 1e9}\n").find("motion.speed_mps: must be in [0, 30]"), std::string::npos);
  EXPECT_NE(errorOf("motion: {yaw_rate_radps: 1e9}\n").find("motion.yaw_rate_radps: must be within +-10"), std::string::npos);
  EXPECT_NE(errorOf("motion: {deck: {roll_amplitude_rad: 0.9}}\n").find("motion.deck.roll_amplitude_rad: must be within +-0.5, got 0.9"), std::string::npos);
  EXPECT_NE(errorOf("localisation: {rate_hz: 30}\n").find("whole number of steps"), std::string::npos);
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
  // A control character in a key or a value: refused, shown escaped, so that the error is one line.
  for (const char* text : {"mo\ntion.speed_mps=1", "seed=1\n---\n2", "seed=\t1", "se\x1b" "ed=1"}) {
    try {
      parseConfigOverride(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).find_first_of("\n\r\t\x1b"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("holds a control character (shown escaped)"), std::string::npos) << e.what();
    }
  }
  try {
    parseConfigOverride("mo\ntion=1");
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--set mo\\ntion=1: the key holds", 0), 0u) << e.what();
  }
}

TEST(Config, WrittenDefaultsReadBackToTheSameConfig) {
  SimulatorConfig changed;
  changed.seed = 99;
  changed.motion.type = "random";
  changed.motion.random.components = 6;
  changed.localisation.attitude_rad = 0.01;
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

// What yaml-cpp accepts and a config must not: each is an error naming file, line and key.
TEST(Config, DuplicateKeysAreErrorsNamingBothLines) {
  EXPECT_EQ(errorOf("seed: 1\nseed: 2\n"), "test.yaml:2: duplicate key 'seed' (first at line 1)");
  EXPECT_EQ(errorOf("motion:\n  type: circle\n  type: deck\n"), "test.yaml:3: duplicate key 'motion.type' (first at line 2)");
  EXPECT_EQ(errorOf("motion: {type: circle, type: deck}\n"), "test.yaml:1: duplicate key 'motion.type' (first at line 1)");
  // Quoting does not make a key different.
  EXPECT_NE(errorOf("seed: 1\n'seed': 2\n").find("duplicate key 'seed'"), std::string::npos);
}

TEST(Config, ASecondDocumentAndComplexKeysAreErrors) {
  EXPECT_EQ(errorOf("seed: 1\n---\nseed: 2\n"), "test.yaml:2: a second YAML document (after '---'): one document expected");
  // yaml-cpp yields empty documents without end on this (found by fuzz_spec): refused at once.
  EXPECT_EQ(errorOf(",#A\x92"), "test.yaml:1: YAML syntax error: text the parser cannot read");
  EXPECT_NE(errorOf("seed: 1\n---\n").find("a second YAML document"), std::string::npos);
  EXPECT_EQ(readText("---\nseed: 4\n...\n").seed, 4u);  // one document, with its markers
  EXPECT_EQ(errorOf("? [a, b]\n: 1\n"), "test.yaml:1: a key must be a name, got a list (a complex '?' key)");
  EXPECT_EQ(errorOf("motion:\n  ? {a: 1}\n  : 2\n"), "test.yaml:2: motion: a key must be a name, got a map (a complex '?' key)");
  EXPECT_NE(errorOf("~: 1\n").find("a key must be a name, got nothing"), std::string::npos);
}

TEST(Config, NumbersThatOverflowOrAreNoNumbersAreRefused) {
  EXPECT_EQ(errorOf("step_s: 1e400\n"), "test.yaml:1: step_s: out of the range of a double (magnitude 1e-308 to 1e308), got '1e400'");
  EXPECT_NE(errorOf("step_s: -1e-400\n").find("out of the range of a double"), std::string::npos);
  EXPECT_EQ(errorOf("step_s: .inf\n"), "test.yaml:1: step_s: expected a finite number, got '.inf'");
  EXPECT_EQ(errorOf("step_s: 0x10\n"), "test.yaml:1: step_s: expected a number, got '0x10'");
  EXPECT_EQ(errorOf("step_s: 1,5\n"), "test.yaml:1: step_s: expected a number, got '1,5'");
  EXPECT_EQ(errorOf("step_s: ''\n"), "test.yaml:1: step_s: expected a number, got ''");
  EXPECT_EQ(errorOf("seed: 18446744073709551616\n"),
            "test.yaml:1: seed: out of range (at most 18446744073709551615), got '18446744073709551616'");
  EXPECT_EQ(errorOf("motion:\n  random:\n    components: 3000000000\n"),
            "test.yaml:3: motion.random.components: out of range (at most 2147483647), got '3000000000'");
  EXPECT_EQ(errorOf("motion: {random: {components: 2.5}}\n"),
            "test.yaml:1: motion.random.components: expected a whole number, got '2.5'");
  // What is a number reads exactly: signs, exponents, a subnormal, the largest double (read
  // without validate(), whose physical range would refuse it).
  EXPECT_EQ(readText("motion: {speed_mps: +1.5e+0}\n").motion.speed_mps, 1.5);
  EXPECT_EQ(readText("seed: +18446744073709551615\n").seed, 18446744073709551615u);
  SimulatorConfig extreme;
  YamlConfigReader reader = YamlConfigReader::fromString("initial_position_N_m: [-0.0, 4.9e-324, 1.7976931348623157e308]\n", "test.yaml");
  extreme.visit(reader);
  reader.finish();
  EXPECT_EQ(extreme.initial_position_N_m, Eigen::Vector3d(-0.0, 4.9e-324, 1.7976931348623157e308));
  EXPECT_TRUE(std::signbit(extreme.initial_position_N_m.x()));
}

TEST(Config, ValuesFromSetAreNamedAsSuch) {
  EXPECT_EQ(errorOf("motion: {type: circle}\n", {{"motion.speed_mps", "fast"}}),
            "--set motion.speed_mps: expected a number, got 'fast'");
  // The key as the user typed it, also when a caller routed it elsewhere (fly's controller.*).
  EXPECT_EQ(errorOf("{}", {{"motion.speed_mps", "fast", "controller.motion.speed_mps"}}),
            "--set controller.motion.speed_mps: expected a number, got 'fast'");
  EXPECT_EQ(errorOf("{}", {{"motion", "{speed_mps: fast}"}}), "--set motion: motion.speed_mps: expected a number, got 'fast'");
  EXPECT_EQ(errorOf("{}", {{"motion.speed_mps", ""}}), "--set motion.speed_mps: empty value");
  EXPECT_EQ(errorOf("{}", {{"motion..speed_mps", "1"}}), "--set motion..speed_mps: a key with an empty part");
  EXPECT_EQ(errorOf("{}", {{"motion", "{speed_mps: 1, speed_mps: 2}"}}), "--set motion: duplicate key 'speed_mps'");
  EXPECT_EQ(errorOf("{}", {{"seed", "1\n---\n2"}}), "--set seed: a second YAML document (after '---'): one document expected");
  EXPECT_EQ(errorOf("{}", {{"motion.typo", "1"}}).rfind("--set motion.typo: unknown key 'motion.typo'", 0), 0u);
}

// A simulator config's load from `yaml` as sim.yaml: its error, or "no error".
std::string simulatorLoadError(const std::string& yaml, const std::vector<ConfigOverride>& overrides = {}) {
  try {
    SimulatorConfig config;
    loadConfigText(yaml, "sim.yaml", overrides, config);
  } catch (const InputError& error) {
    return std::string(error.what());
  }
  return std::string("no error");
}

// validate() names a field; the loader says where that field was given.
TEST(Config, ValidationErrorsNameTheLineOfTheField) {
  EXPECT_EQ(simulatorLoadError("seed: 1\nmotion:\n  speed_mps: -1\n"), "sim.yaml:3: motion.speed_mps: must be in [0, 30], got -1");
  EXPECT_EQ(simulatorLoadError("seed: 1\n", {{"motion.speed_mps", "-1"}}), "--set motion.speed_mps: must be in [0, 30], got -1");
  EXPECT_EQ(simulatorLoadError("seed: 1\n"), "no error");
  EXPECT_EQ(simulatorLoadError("{}", {{"motion", "{speed_mps: -1}"}}), "--set motion: motion.speed_mps: must be in [0, 30], got -1");
  // A shorthand option named as the origin is named as such.
  EXPECT_EQ(simulatorLoadError("{}", {{"motion.speed_mps", "-1", "--v"}}), "--v: motion.speed_mps: must be in [0, 30], got -1");
  EXPECT_EQ(simulatorLoadError("wind:\n  gust_time_constant_s: [1, -1, 1]\n"),
            "sim.yaml:2: wind.gust_time_constant_s: must be in [0.01, 1000] on each axis, got -1");
}

// The simulator's `estimate:` (the localisation's noise) is `localisation:`, apart from the
// controller's `estimator:`: the old key is refused with one line naming the new one.
TEST(Config, TheRenamedEstimateSectionIsRefusedNamingItsNewKey) {
  EXPECT_EQ(simulatorLoadError("seed: 1\nestimate:\n  latency_s: 0.1\n"), "sim.yaml:2: estimate: renamed to localisation");
  EXPECT_EQ(simulatorLoadError("{}", {{"estimate.latency_s", "0.1"}}), "--set estimate.latency_s: estimate: renamed to localisation");
  EXPECT_EQ(simulatorLoadError("localisation:\n  latency_s: 0.1\n"), "no error");
}

TEST(Config, RunawayDocumentsAreRefusedQuickly) {
  // Nine aliases of nine aliases ...: a few hundred bytes that expand to 9^9 nodes.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string index = std::to_string(i), previous = std::to_string(i - 1);
    bomb += "a";
    bomb += index;
    bomb += ": &a";
    bomb += index;
    bomb += " [";
    for (int k = 0; k < 9; ++k) {
      bomb += k ? ", *a" : "*a";
      bomb += previous;
    }
    bomb += "]\n";
  }
  EXPECT_NE(errorOf(bomb).find("more than 1000000 YAML nodes"), std::string::npos);
  for (const int depth : {200, 5000, 100000}) {  // ours, yaml-cpp's depth guard, and beyond
    const std::string deep = "seed: " + std::string(depth, '[') + std::string(depth, ']') + "\n";
    EXPECT_EQ(errorOf(deep).rfind("test.yaml:1: ", 0), 0u) << errorOf(deep);
    EXPECT_NE(errorOf(deep).find("nested"), std::string::npos) << errorOf(deep);
  }
}

TEST(Config, ADirectoryIsRefusedBeforeYamlReadsIt) {
  const std::string folder = ::testing::TempDir();
  try {
    YamlConfigReader::fromFile(folder);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), folder + ": is a directory, expected a file");
  }
}

// The bound is pi rounded up at four decimals: a half turn written 3.1416 is accepted, a hair
// beyond it is not.
TEST(Config, InitialRotationUpToAHalfTurnWrittenAt4Decimals) {
  SimulatorConfig config;
  config.initial_rotation_N_rad = {0.0, 3.1416, 0.0};
  EXPECT_NO_THROW(validateConfig(config));
  config.initial_rotation_N_rad = {0.0, 0.0, -3.1416};
  EXPECT_NO_THROW(validateConfig(config));
  config.initial_rotation_N_rad = {0.0, 3.14161, 0.0};
  EXPECT_THROW(validateConfig(config), InputError);
}

// A periodic plan flies three laps; any other its duration plus 5 s, a landing when it ends
// within 5 cm of N's origin.
TEST(FlightRules, APlanFliesThreeLapsOrFiveSecondsMoreAndLandsWithin5cm) {
  Reference reference;
  reference.duration_s = 8.0;
  reference.samples.resize(2);
  reference.samples.back().p_N_m = {0.0, 0.0499, 0.0};
  sim::FlightRules rules = sim::fixedPlanRules(reference);
  EXPECT_EQ(rules.duration_s, 13.0);
  EXPECT_TRUE(rules.stop_at_touchdown);
  EXPECT_EQ(rules.lap_period_s, 0.0);
  reference.samples.back().p_N_m = {0.0, 0.0501, 0.0};
  EXPECT_FALSE(sim::fixedPlanRules(reference).stop_at_touchdown);
  reference.periodic = true;
  reference.samples.back().p_N_m = {0.0, 0.0, 0.0};
  rules = sim::fixedPlanRules(reference);
  EXPECT_EQ(rules.duration_s, 24.0);
  EXPECT_FALSE(rules.stop_at_touchdown);
  EXPECT_EQ(rules.lap_period_s, 8.0);
}

// The schema is what the writer prints and the checker checks: each field's path from the
// sections, its value as YAML and its declared range.
TEST(ConfigSchema, NamesEveryFieldByItsPathWithItsValueAndRange) {
  const SimulatorConfig defaults;  // named: GCC 12 warns falsely (-Wmaybe-uninitialized) on a temporary here
  const std::vector<ConfigEntry> schema = configSchema(defaults);
  const auto find = [&](const std::string& path) {
    for (const ConfigEntry& entry : schema)
      if (entry.path == path) return entry;
    ADD_FAILURE() << path << " not in the schema";
    return ConfigEntry{};
  };
  const ConfigEntry speed = find("motion.speed_mps");
  EXPECT_EQ(speed.value, formatNumber(defaults.motion.speed_mps));
  ASSERT_TRUE(speed.has_range);
  EXPECT_EQ(speed.range.text(), "in [0, 30]");
  EXPECT_TRUE(find("motion").container);
  EXPECT_FALSE(find("motion.type").has_range);
  // The writer's comment carries the same range text.
  EXPECT_NE(defaultsAsYaml<SimulatorConfig>().find("  speed_mps: " + speed.value + "  # " + speed.doc + "; " + speed.range.text() + "\n"),
            std::string::npos);
}

// A key named in code comes from its declaration: the path of a member, a section's too.
TEST(ConfigSchema, FieldPathNamesAMemberAsItsDeclarationDoes) {
  const SimulatorConfig config;
  EXPECT_EQ(fieldPath(config, config.motion.speed_mps), "motion.speed_mps");
  EXPECT_EQ(fieldPath(config, config.motion), "motion");  // not its first field, at the same address
  EXPECT_EQ(fieldPath(config, config.seed), "seed");
  const study::SweepSpec spec;
  EXPECT_EQ(fieldPath(spec, spec.v_mps), "v_mps");
  EXPECT_EQ(configTopLevelKeys(spec).front(), "name");
  EXPECT_THROW(fieldPath(spec, spec.r_m.bounds), std::logic_error);  // not a visited field
}

// An open bound is still a finite one: infinity is outside every declared range.
TEST(ConfigSchema, RangesRefuseNonFiniteValues) {
  EXPECT_TRUE(Range::above(0.0).contains(1e300));
  EXPECT_FALSE(Range::above(0.0).contains(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(Range::finite().contains(std::nan("")));
  EXPECT_EQ(Range::above(0.0).text(), "> 0");
  EXPECT_EQ(Range::below(0.0).text(), "< 0");
  EXPECT_EQ(Range::atLeast(1).text(), "at least 1");
}

// A section's field is named once by its path from the sections, its range declared with
// it: the runtime's clocks and ids (their own configs, checked as sections).
TEST(ConfigSchema, TheRuntimesSectionsNameTheirFieldsOnce) {
  const auto errorOf = [](const runtime::RuntimeConfig& config) {
    try {
      validateConfig(config);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  runtime::RuntimeConfig config;
  EXPECT_EQ(errorOf(config), "accepted");
  config.arrival_clock.window_s = -1.0;
  EXPECT_EQ(errorOf(config), "arrival_clock.window_s: must be > 0, got -1");
  config = {};
  config.timesync.min_samples = 65;
  EXPECT_EQ(errorOf(config), "timesync.min_samples: must be in [1, 64], got 65");
  config = {};
  config.geofence.min_height_m = 0.0;
  EXPECT_EQ(errorOf(config), "geofence.min_height_m: must be < 0, got 0");
  config = {};
  config.systems.target = 1;
  EXPECT_EQ(errorOf(config), "systems.target: must differ from autopilot (1), got 1");
}

}  // namespace
}  // namespace coni
