// Fault injection: through each fault the controller keeps finite commands within its
// bounds, the flight says which fault was on and when, and after the fault ends the true
// error returns to its nominal band within the documented 3 s. Prints the fault table.
// Also the flight's outcome: collision with a scene object, divergence, a start away from
// the reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"

namespace coni::sim {
namespace {

constexpr double kRecoveryBound_s = 3.0;  // docs/simulator.md#faults

struct FaultCase {
  const char* name;
  std::vector<std::pair<std::string, double>> keys;  // faults.<name>.<key> = value
  unsigned bit;
};

void PrintTo(const FaultCase& c, std::ostream* out) { *out << c.name; }

SimulatorConfig faultConfig(const FaultCase& c) {
  SimulatorConfig config;
  config.motion.type = "circle";
  config.motion.speed_mps = 1.0;
  config.motion.yaw_rate_radps = 0.31;
  std::vector<ConfigOverride> overrides = {{std::string("faults.") + c.name + ".start_s", "3"},
                                           {std::string("faults.") + c.name + ".duration_s", "1"}};
  for (const auto& [key, value] : c.keys) overrides.push_back({std::string("faults.") + c.name + "." + key, formatNumber(value)});
  loadConfig("", overrides, config);
  return config;
}

const std::vector<FaultCase>& faultCases() {
  static const std::vector<FaultCase> cases = {
      {"estimate_dropout", {}, kFaultEstimateDropout},
      {"estimate_nan", {}, kFaultEstimateNan},
      {"estimate_outlier", {{"magnitude_m", 0.3}}, kFaultEstimateOutlier},
      {"imu_dropout", {}, kFaultImuDropout},
      {"imu_outlier", {{"accel_mps2", 20.0}, {"gyro_radps", 2.0}}, kFaultImuOutlier},
      {"latency_step", {{"extra_latency_s", 0.1}}, kFaultLatencyStep},
      {"rotor_loss", {{"rotor", 1}, {"fraction", 0.2}}, kFaultRotorLoss},
  };
  return cases;
}

// Flies the fault with `controller` and checks what every controller must do through it.
void checkFault(const FaultCase& c, const onboard::OnboardConfig& controller, bool paper_loop) {
  FlightOptions options;
  options.duration_s = 9.0;
  const FlightResult r = fly(faultConfig(c), controller, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
  const FaultRecovery& f = r.metrics.faults;
  EXPECT_EQ(r.metrics.outcome.outcome, FlightOutcome::kCompleted) << r.metrics.outcome.reason;
  ASSERT_TRUE(f.any);
  EXPECT_TRUE(f.commands_finite);
  EXPECT_LE(f.max_command_deviation, 1e-9);
  EXPECT_EQ(f.fault_steps, 100);  // 1 s at 100 Hz: the status says when the fault was on
  int flagged = 0;
  for (const auto& row : r.log) {
    flagged += (row.faults & c.bit) != 0;
    EXPECT_EQ((row.faults & c.bit) != 0, row.t_s >= 3.0 - 1e-9 && row.t_s < 4.0 - 1e-9) << row.t_s;
  }
  EXPECT_EQ(flagged, 100);
  if (paper_loop && c.bit == kFaultEstimateNan) {  // the controller saw the NaN and said so (the estimator gates it)
    EXPECT_GT(r.metrics.status_counts[static_cast<int>(mpc::SolveStatus::kInvalidInput)], 0);
  }
  ASSERT_TRUE(std::isfinite(f.recovery_s)) << "never recovered; worst " << f.worst_true_error_m;
  EXPECT_LE(f.recovery_s, kRecoveryBound_s);
  std::printf("| %-16s | %-8s | %8.2f | %10.4f | %10.4f | %6d |\n", c.name, paper_loop ? "baseline" : "default", f.recovery_s,
              f.worst_true_error_m, f.nominal_true_error_m, r.metrics.fallbacks);
}

class Faults : public ::testing::TestWithParam<FaultCase> {};

// The paper's loop (the MPC on the newest measurement).
TEST_P(Faults, FiniteBoundedCommandsStatusAndRecovery) {
  checkFault(GetParam(), onboard::OnboardConfig::paperLoop(), true);
}

// The default controller: the relative-state estimator in the loop, which gates, predicts
// through and resets after what the fault does to its inputs.
TEST_P(Faults, FiniteBoundedCommandsStatusAndRecoveryOnTheDefaultController) {
  checkFault(GetParam(), onboard::controllerPreset("default"), false);
}

INSTANTIATE_TEST_SUITE_P(Each, Faults, ::testing::ValuesIn(faultCases()),
                         [](const ::testing::TestParamInfo<FaultCase>& info) { return std::string(info.param.name); });

TEST(Faults, AStartAwayFromTheReferenceIsFlownFromThereAndRecovers) {
  SimulatorConfig config;
  config.start_offset_N_m = {0.8, -0.5, -0.6};
  FlightOptions options;
  options.duration_s = 6.0;
  const FlightResult r = flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
  EXPECT_LT((r.metrics.start_N_m - Eigen::Vector3d(-0.2, -0.5, 1.4)).norm(), 1e-12);
  EXPECT_LT((r.log.front().truth.p_N_m - Eigen::Vector3d(-0.2, -0.5, 1.4)).norm(), 1e-9);  // it really started there
  EXPECT_EQ(r.metrics.outcome.outcome, FlightOutcome::kCompleted);
  double settled = -1.0;
  for (const auto& row : r.log)
    if (row.true_error_m > 0.05) settled = -1.0;
    else if (settled < 0.0) settled = row.t_s;
  EXPECT_GT(settled, 0.0);
  EXPECT_LT(settled, kRecoveryBound_s);
  std::printf("| %-16s | %-8s | %8.2f | %10.4f | %10s | %6d |\n", "start_offset", "baseline", settled, r.metrics.max_true_error_m, "-",
              r.metrics.fallbacks);
}

TEST(Outcome, ALargeEstimateLatencyEndsAsDiverged) {
  // 0.3 s of latency runs away (issue 13's 250 m): the flight must end as diverged, early.
  SimulatorConfig config;
  config.motion.type = "circle";
  config.localisation.latency_s = 0.3;
  FlightOptions options;
  options.duration_s = 20.0;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
  EXPECT_EQ(m.outcome.outcome, FlightOutcome::kDiverged) << m.outcome.reason;
  EXPECT_LT(m.max_true_error_m, 2.0 + 1.0);  // stopped at the bound, not 250 m out
}

TEST(Outcome, AFlightWithNoMeasurementHasNoErrorE) {
  // Every measurement dropped, the start's too: the controller flies on the simulator's
  // stand-in (the start, on the reference), so e taken on it would be exactly 0. It is not an
  // estimate: e is not applicable (NaN, null in the report) and no step counts as on one.
  SimulatorConfig config;
  config.motion.type = "circle";
  config.faults.estimate_dropout.start_s = 0.0;
  config.faults.estimate_dropout.duration_s = 2.0;
  FlightOptions options;
  options.duration_s = 2.0;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
  EXPECT_EQ(m.estimate_steps, 0);
  EXPECT_TRUE(std::isnan(m.mean_error_m));
  EXPECT_GT(m.steps, 0);
  EXPECT_GT(m.mean_true_error_m, 0.0);  // the truth is still measured
}

TEST(Outcome, FlyingIntoASceneObjectIsACollisionNamingIt) {
  geometry::Scene scene;
  geometry::BoxConfig post;
  post.name = "post";
  post.centre_N_m = {0.0, 0.0, 2.0};
  post.size_m = {0.1, 0.1, 1.0};
  scene.boxes.push_back(post);
  SimulatorConfig config;
  config.start_from_reference = false;
  config.initial_position_N_m = {-1.0, 0.0, 2.0};
  FlightOptions options;
  options.duration_s = 6.0;
  options.scene = &scene;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPointWindow({1.0, 0.0, 2.0}), options).metrics;
  EXPECT_EQ(m.outcome.outcome, FlightOutcome::kCollision);
  EXPECT_EQ(m.outcome.object, "post");
  EXPECT_GT(m.outcome.time_s, 0.3);
  EXPECT_LT(m.outcome.time_s, 3.0);
  // Beside the post, with clearance, no collision.
  scene.boxes[0].centre_N_m = {0.0, 1.0, 2.0};
  EXPECT_EQ(flyPaperLoop(config, mpc::FixedPointWindow({1.0, 0.0, 2.0}), options).metrics.outcome.outcome,
            FlightOutcome::kCompleted);
}

TEST(Outcome, AStartThatWouldBeIgnoredIsRefused) {
  // start_from_reference replaces initial_*: one given with it is an error naming it, not a
  // flight that silently starts elsewhere.
  SimulatorConfig config;
  config.initial_position_N_m = {5.0, 5.0, 5.0};
  FlightOptions options;
  options.duration_s = 0.1;
  const mpc::FixedPointWindow window({1.0, 0.0, 2.0});
  try {
    flyPaperLoop(config, window, options);
    ADD_FAILURE() << "an ignored initial_position_N_m was flown";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("initial_position_N_m: given, but start_from_reference is true", 0), 0u) << error.what();
  }
  const SimulatorConfig defaults;
  config.initial_position_N_m = defaults.initial_position_N_m;
  config.initial_velocity_N_mps = {0.0, 1.0, 0.0};
  EXPECT_THROW(flyPaperLoop(config, window, options), InputError);
  config.start_from_reference = false;  // there it is the start
  EXPECT_NO_THROW(flyPaperLoop(config, window, options));
}

TEST(Outcome, AStartBelowTheDeckIsRefused) {
  // A skid below the deck plane is inside the vehicle: bad input naming the start, not a
  // ground strike at t = 0. On the deck (the skids at z = 0) is a start.
  SimulatorConfig config;
  FlightOptions options;
  options.duration_s = 0.2;
  try {
    flyPaperLoop(config, mpc::FixedPointWindow({0.0, 0.0, -1.0}), options);
    ADD_FAILURE() << "a start 1 m below the deck was flown";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("start_N_m: [0, 0, -1] puts a skid", 0), 0u) << error.what();
  }
  double lowest_skid_B = 0.0;
  for (int k = 0; k < config.contact.skidCount(); ++k) lowest_skid_B = std::min(lowest_skid_B, config.contact.skid_B_m(k).z());
  EXPECT_NO_THROW(flyPaperLoop(config, mpc::FixedPointWindow({0.0, 0.0, -lowest_skid_B}), options));
}

TEST(Outcome, DifferentSeedsOfFaultWindowsAtARateAreDrawnPerSeed) {
  // Windows at a rate are a seeded Poisson process: 2 per second over 100 s, 0.1 s each.
  FaultsConfig faults;
  faults.estimate_dropout.rate_per_s = 2.0;
  faults.estimate_dropout.duration_s = 0.1;
  const FaultSchedule a(faults, 100.0, 1), b(faults, 100.0, 1), c(faults, 100.0, 2);
  int active_a = 0, differ = 0;
  for (int k = 0; k < 10000; ++k) {
    const double t = 0.01 * k;
    active_a += a.active(kFaultEstimateDropout, t);
    EXPECT_EQ(a.activeMask(t), b.activeMask(t));
    differ += a.activeMask(t) != c.activeMask(t);
  }
  // Covered fraction of a Poisson process of windows: 1 - exp(-rate duration) = 18 %.
  EXPECT_NEAR(active_a / 10000.0, 1.0 - std::exp(-0.2), 0.05);
  EXPECT_GT(differ, 0);
}

// A fault that acts only through the rate loop's rotors has no effect in the ideal mode: it
// would count fault steps that changed nothing, so the config is refused naming both.
TEST(Faults, ARotorLossInTheIdealModeIsRefused) {
  SimulatorConfig config;
  config.quadrotor.mode = "ideal";
  config.faults.rotor_loss.duration_s = 3.0;
  config.faults.rotor_loss.fraction = 0.5;
  try {
    validateConfig(config);
    ADD_FAILURE() << "a rotor loss in the ideal mode was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("faults.rotor_loss: acts only in quadrotor.mode rate-loop (the mode is 'ideal')", 0), 0u)
        << error.what();
  }
  config.faults.rotor_loss.fraction = 0.0;  // off: nothing to refuse
  EXPECT_NO_THROW(validateConfig(config));
  config.rate_gyro.noise_radps = 0.01;  // the rate loop's gyro, too
  EXPECT_THROW(validateConfig(config), InputError);
  config.rate_gyro.noise_radps = 0.0;
  config.quadrotor.mode = "rate-loop";
  config.faults.rotor_loss.fraction = 0.5;
  EXPECT_NO_THROW(validateConfig(config));
}

// A window is within the flight: one that opens at or after its end is refused, one that
// runs past it is reported ending with the flight.
TEST(Faults, AWindowFromTheFlightsEndOnIsRefusedAndOneRunningPastItIsClipped) {
  FaultsConfig faults;
  faults.estimate_nan.start_s = 2.0;
  faults.estimate_nan.duration_s = 1.0;
  try {
    const FaultSchedule schedule(faults, 2.0, 1);
    ADD_FAILURE() << "a window opening at the flight's end was accepted";
  } catch (const InputError& error) {
    // Named within the faults' section; the simulator adds where that section was given (faults.).
    EXPECT_EQ(std::string(error.what()), "estimate_nan.start_s: must be before the flight's end at 2 s (a window from there "
                                         "on never acts), got 2");
  }
  faults.estimate_nan.start_s = 0.5;
  const FaultSchedule schedule(faults, 1.0, 1);
  EXPECT_EQ(schedule.firstStart_s(), 0.5);
  EXPECT_EQ(schedule.lastEnd_s(), 1.0);
  SimulatorConfig config;
  config.faults = faults;
  FlightOptions options;
  options.duration_s = 1.0;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
  EXPECT_EQ(m.faults.last_end_s, 1.0);
  EXPECT_LE(m.faults.fault_steps, 50);
}

}  // namespace
}  // namespace coni::sim
