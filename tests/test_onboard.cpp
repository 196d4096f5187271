// The onboard controller (onboard/) in the closed loop: its whole config echoed in the run's
// inputs (the composition itself: test_onboard_config.cpp), the estimator in the closed loop against the
// world-frame truth, outliers rejected in flight, determinism per seed, and each feature
// switch doing what it says.
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/config_json.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/sim/run_report.hpp"
#include "coni/trajectories/spec.hpp"
#include "support/straight_pass.hpp"

namespace coni::onboard {
namespace {

// The default preset with the relative-state estimator in the loop.
OnboardConfig withEstimator() {
  OnboardConfig config = controllerPreset("default");
  config.estimator.enabled = true;
  return config;
}

TEST(OnboardConfig, RunInputsEchoTheWholeConfig) {
  sim::RunInputs inputs;
  inputs.scheme = "fixed-point";
  inputs.controller = controllerPreset("default");
  inputs.controller_preset = "default";
  const std::string json = sim::runJson(inputs, sim::FlightMetrics{});
  for (const char* key : {"\"controller_preset\":\"default\"", "\"solver\":\"rti\"", "\"vz_bound\":{\"enabled\":",
                          "\"estimator\":{\"enabled\":true,\"known_delays\":true", "\"bias_walk_mps3_rthz\":",
                          "\"beta\":{\"source\":\"frame-filter\",\"hold_s\":0.2}", "\"estimator\":null"})
    EXPECT_NE(json.find(key), std::string::npos) << key;  // the last: the metrics' estimator of an empty flight
  // The files flown are named by their bytes' digests too (null when none), for coni playback.
  EXPECT_NE(json.find("\"reference_fnv1a64\":null,\"scene_fnv1a64\":null"), std::string::npos) << json;
  inputs.reference_fnv1a64 = "0123456789abcdef";
  EXPECT_NE(sim::runJson(inputs, sim::FlightMetrics{}).find("\"reference_fnv1a64\":\"0123456789abcdef\""), std::string::npos);
}

// The echo of v and omega is what the motion flew: null where it reads neither (still,
// random) or no yaw rate (s-curve), the values where it does (circle, deck).
TEST(OnboardConfig, RunInputsEchoVAndOmegaOnlyWhereTheMotionFliesThem) {
  sim::RunInputs inputs;
  inputs.scheme = "fixed-point";
  inputs.simulator.motion.speed_mps = 0.75;
  inputs.simulator.motion.yaw_rate_radps = 0.25;
  const std::pair<const char*, const char*> echoes[] = {
      {"still", "\"v_mps\":null,\"omega_radps\":null"}, {"circle", "\"v_mps\":0.75,\"omega_radps\":0.25"},
      {"s-curve", "\"v_mps\":0.75,\"omega_radps\":null"}, {"random", "\"v_mps\":null,\"omega_radps\":null"},
      {"deck", "\"v_mps\":0.75,\"omega_radps\":0.25"}};
  for (const auto& [type, echo] : echoes) {
    inputs.simulator.motion.type = type;
    EXPECT_NE(sim::runJson(inputs, sim::FlightMetrics{}).find(echo), std::string::npos) << type << ": " << echo;
  }
}

// An option the motion does not read is refused, naming the option, the key and the motion;
// one it reads, or a file's key, passes.
TEST(OnboardConfig, AMotionKeyTheMotionDoesNotReadIsRefused) {
  auto message = [](const std::string& type, const std::vector<ConfigOverride>& overrides) -> std::string {
    try {
      sim::requireMotionReads(type, overrides);
    } catch (const InputError& error) {
      return error.what();
    }
    return "";
  };
  EXPECT_EQ(message("random", {{"motion.speed_mps", "1", "--v"}}),
            "--v: motion.speed_mps: not used by motion 'random' (it reads ramp_s, initial_position_W_m, initial_yaw_rad, random.*)");
  EXPECT_EQ(message("s-curve", {{"motion.yaw_rate_radps", "0.31", "--omega"}}).rfind("--omega: motion.yaw_rate_radps: not used by motion 's-curve'", 0), 0u);
  EXPECT_EQ(message("circle", {{"motion.deck.roll_period_s", "4"}}).rfind("--set motion.deck.roll_period_s: not used by motion 'circle'", 0), 0u);
  // Inside a map value: named by its key under the --set.
  EXPECT_EQ(message("still", {{"motion", "{type: still, speed_mps: 2}"}}).rfind("--set motion: motion.speed_mps: not used by motion 'still'", 0), 0u);
  EXPECT_EQ(message("circle", {{"motion.deck", "{}"}}).rfind("--set motion.deck: not used by motion 'circle'", 0), 0u);
  EXPECT_EQ(message("circle", {{"motion.speed_mps", "1", "--v"}, {"motion.yaw_rate_radps", "0.3", "--omega"}, {"seed", "3"}}), "");
  EXPECT_EQ(message("deck", {{"motion.deck.roll_period_s", "4"}, {"motion.initial_yaw_rad", "1"}}), "");
  EXPECT_EQ(message("still", {{"motion.initial_position_W_m", "[1, 0, 0]"}, {"seed", "9"}}), "");
}

// A circling target flown with exact sensors delivered late: 50 Hz measurements 30 ms old,
// IMU samples 20 ms old, and the command applying one control period after the step.
sim::SimulatorConfig noiselessDelayedConfig() {
  sim::SimulatorConfig c = sim::loadSimulatorConfig("ideal", "", {});
  c.motion.type = "circle";
  c.motion.speed_mps = 1.0;
  c.motion.yaw_rate_radps = 0.5;
  c.quadrotor.mode = "ideal";  // the commanded rates exactly: the estimator's model is the truth's
  c.localisation.rate_hz = 50.0;
  c.localisation.latency_s = 0.03;
  c.imu.latency_s = 0.02;
  c.delay.transport_s = 0.01;
  return c;
}

using test::straightPass;

TEST(EstimatorInTheLoop, OnANoiselessRunX0IsTheTrueStateWhenTheCommandApplies) {
  OnboardConfig config = withEstimator();
  config.estimator.filter.frame_source = "raw";  // exact samples: no filter lag
  // The flown vehicle (the paper's) has no drag, so the model carries none: the exact model.
  sim::FlightOptions options;
  options.duration_s = 6.0;
  const mpc::FixedPlanWindow pass(straightPass());
  const sim::FlightResult r = sim::fly(noiselessDelayedConfig(), config, pass, options);
  ASSERT_TRUE(sim::flightSucceeded(r.metrics.outcome.outcome));
  EXPECT_EQ(r.metrics.estimator.forward_delay_s, 0.01);
  // Row i's x0 describes t_i + 10 ms: the truth of row i + 1. The raw measurement that has
  // arrived is 30 to 50 ms old and then 10 ms to the apply time: at 0.5 m/s, 2 to 3 cm behind.
  double worst_p = 0.0, worst_v = 0.0, worst_q = 0.0, worst_raw = 0.0;
  for (std::size_t i = 100; i + 1 < r.log.size(); ++i) {
    const sim::FlightLogRow &row = r.log[i], &next = r.log[i + 1];
    ASSERT_NEAR(row.estimate_stamp_s, next.t_s, 1e-9);
    worst_p = std::max(worst_p, (row.estimate.p_N_m - next.truth.p_N_m).norm());
    worst_v = std::max(worst_v, (row.estimate.v_N_mps - next.truth.v_N_mps).norm());
    worst_q = std::max(worst_q, row.estimate.q_NB.angularDistance(next.truth.q_NB));
  }
  std::printf("x0 against the truth at the apply time: |p| %.2e m, |v| %.2e m/s, attitude %.2e rad\n", worst_p, worst_v, worst_q);
  // Measured: 5.6e-5 m, 3.9e-3 m/s, 8.5e-5 rad. The velocity is the loosest: a few mm/s
  // (under 1 % of the 0.5 m/s it flies) that the bias state trades against it while the
  // gyro-driven frame speeds up; the position stays within 0.1 mm.
  EXPECT_LT(worst_p, 2e-4);
  EXPECT_LT(worst_v, 1e-2);
  EXPECT_LT(worst_q, 2e-4);
  // Without the estimator the MPC runs on the newest measurement, which lags.
  const sim::FlightResult baseline =
      sim::fly(noiselessDelayedConfig(), controllerPreset("baseline"), pass, options);
  for (std::size_t i = 100; i + 1 < baseline.log.size(); ++i)
    worst_raw = std::max(worst_raw, (baseline.log[i].estimate.p_N_m - baseline.log[i].truth.p_N_m).norm());
  EXPECT_GT(worst_raw, 100.0 * worst_p);
}

TEST(EstimatorInTheLoop, OutliersAreRejectedInFlight) {
  sim::SimulatorConfig c = sim::loadSimulatorConfig("paper", "", {});
  c.motion.type = "circle";
  c.motion.yaw_rate_radps = 0.71;
  c.localisation.rate_hz = 50.0;
  c.localisation.latency_s = 0.03;
  c.localisation.outlier_probability = 0.05;
  c.localisation.outlier_m = 0.5;  // 20 sigma of the measurement noise
  sim::FlightOptions options;
  options.duration_s = 8.0;
  // The worst distance of the MPC's x0 from the truth at the time it describes (after 1 s).
  auto worstX0Error = [](const sim::FlightResult& r) {
    double worst = 0.0;
    for (std::size_t i = 100; i + 1 < r.log.size(); ++i)
      worst = std::max(worst, (r.log[i].estimate.p_N_m - r.log[i + 1].truth.p_N_m).norm());
    return worst;
  };
  const sim::FlightResult gated = sim::fly(c, withEstimator(), mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
  const sim::EstimatorMetrics& e = gated.metrics.estimator;
  EXPECT_GT(e.outliers_arrived, 10);
  // Every outlier rejected, and at most a few consistent measurements (the gate's 0.05 %).
  EXPECT_GE(e.counts.measurements_rejected, e.outliers_arrived);
  EXPECT_LE(e.counts.measurements_rejected, e.outliers_arrived + 3);
  EXPECT_EQ(e.counts.resets, 0);
  // So no outlier reaches the MPC: its x0 stays within a few sigma of the truth, where with
  // the gate off each outlier drags the estimate towards it.
  OnboardConfig ungated = withEstimator();
  ungated.estimator.filter.gate_probability = 1.0;
  const sim::FlightResult open = sim::fly(c, ungated, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
  EXPECT_EQ(open.metrics.estimator.counts.measurements_rejected, 0);
  const double worst_gated = worstX0Error(gated), worst_open = worstX0Error(open);
  std::printf("worst |x0 - truth|: %.3f m gated, %.3f m ungated\n", worst_gated, worst_open);
  EXPECT_LT(worst_gated, 0.05);  // measured 0.014 m
  EXPECT_GT(worst_open, 1.5 * worst_gated);  // measured 0.026 m: its gain is small, but it is pulled
  // The paper's loop runs on the newest measurement, outliers and all.
  const sim::FlightResult raw = sim::fly(c, controllerPreset("baseline"), mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
  double worst_raw = 0.0;
  for (const sim::FlightLogRow& row : raw.log) worst_raw = std::max(worst_raw, (row.estimate.p_N_m - row.truth.p_N_m).norm());
  EXPECT_GT(worst_raw, 0.4);
}

sim::FlightResult realisticFlight(const OnboardConfig& config, std::uint64_t seed, double seconds) {
  sim::SimulatorConfig c = sim::loadSimulatorConfig("realistic", "", {{"seed", std::to_string(seed)}});
  c.motion.type = "circle";
  c.motion.yaw_rate_radps = 0.71;
  sim::FlightOptions options;
  options.duration_s = seconds;
  return sim::fly(c, config, mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
}

TEST(EstimatorInTheLoop, SameSeedSameFlight) {
  const OnboardConfig config = withEstimator();
  auto bytes = [](sim::FlightResult r) {
    for (auto& row : r.log) row.info.time_us = row.input_time_us = row.step_time_us = 0.0;  // wall times: the columns that differ between runs
    return sim::formatFlightLog(r.log);
  };
  const auto a = realisticFlight(config, 3, 2.0), b = realisticFlight(config, 3, 2.0), c = realisticFlight(config, 4, 2.0);
  EXPECT_EQ(bytes(a), bytes(b));
  EXPECT_NE(bytes(a), bytes(c));
  EXPECT_EQ(a.metrics.estimator.counts.measurements_accepted, b.metrics.estimator.counts.measurements_accepted);
}

TEST(FeatureSwitches, TheEstimatorSwitchDecidesWhatTheMpcRunsOn) {
  OnboardConfig on = withEstimator(), off = on;
  off.estimator.enabled = false;
  const auto a = realisticFlight(on, 1, 2.0), b = realisticFlight(off, 1, 2.0);
  // On: x0 describes the apply time, ahead of the step; off: the newest measurement's stamp, behind it.
  int ahead = 0;
  for (const auto& row : a.log) ahead += row.estimate_stamp_s > row.t_s;
  EXPECT_GE(ahead, static_cast<int>(a.log.size()) - 5);  // all but the first steps, before the first measurement (30 ms late)
  for (const auto& row : b.log) EXPECT_LE(row.estimate_stamp_s, row.t_s);
  EXPECT_GT(a.metrics.estimator.estimator_steps, 190);
  EXPECT_FALSE(b.metrics.estimator.enabled);
}

TEST(FeatureSwitches, BetaFromTheGyroFollowsTheDecksAngularAcceleration) {
  sim::SimulatorConfig c = sim::loadSimulatorConfig("paper", "", {});
  c.motion.type = "deck";
  c.motion.deck.roll_amplitude_rad = 0.15;
  c.motion.deck.roll_period_s = 4.0;  // beta up to 0.37 rad/s^2 about x
  sim::FlightOptions options;
  options.duration_s = 8.0;
  for (bool estimator : {false, true}) {
    OnboardConfig beta = controllerPreset("baseline"), zero = beta;
    beta.estimator.enabled = zero.estimator.enabled = estimator;
    beta.beta.source = "frame-filter";
    const auto with = sim::fly(c, beta, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
    const auto without = sim::fly(c, zero, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
    // The filter's beta lags by about 0.25 s (docs/estimator.md): compare with the truth then.
    double error2 = 0.0, truth2 = 0.0;
    int n = 0;
    for (std::size_t i = 200; i < with.log.size(); ++i) {
      const Eigen::Vector3d lagged = with.log[i - 25].target.angular_accel_N_radps2;
      error2 += (with.log[i].imu.angular_accel_N_radps2 - lagged).squaredNorm();
      truth2 += lagged.squaredNorm();
      ++n;
      EXPECT_EQ(without.log[i].imu.angular_accel_N_radps2, Eigen::Vector3d::Zero());
    }
    EXPECT_LT(std::sqrt(error2 / n), 0.3 * std::sqrt(truth2 / n)) << estimator;
    EXPECT_GT(std::sqrt(truth2 / n), 0.2);
  }
}

TEST(FeatureSwitches, FeedforwardPutsTheFlatnessInputsInTheWindow) {
  const auto authored = trajectories::author(
      trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
  const mpc::FixedPlanWindow window(authored.reference);
  for (bool feedforward : {false, true}) {
    OnboardConfig config = controllerPreset("baseline");
    config.mpc.feedforward = feedforward;
    OnboardController controller(config, vehicles::VehicleDescription{}, 0.0);
    OnboardStepInfo info;
    const mpc::RelativeState start{window.at(2.0, false).p_N_m, window.at(2.0, false).v_N_mps, window.at(2.0, false).q_NB};
    controller.step(2.0, start, mpc::FrameMotion{}, window, info);
    double deviation = 0.0;  // of the window's input reference from hover
    for (const mpc::StageReference& r : controller.references()) deviation = std::max(deviation, (r.u - mpc::Command{}.toVector()).norm());
    if (feedforward) EXPECT_GT(deviation, 0.1);
    else EXPECT_EQ(deviation, 0.0);
  }
}

TEST(FeatureSwitches, TheSoftVerticalSpeedBoundHoldsAFastDescentNearIt) {
  // A 3 m step down: the paper's MPC drops at over 4 m/s; with the bound at 0.5 m/s it comes
  // down near 0.5 m/s (a soft bound: a little above; with the default weight 5 % above).
  sim::SimulatorConfig c = sim::loadSimulatorConfig("ideal", "", {});
  c.start_offset_N_m = {0.0, 0.0, 3.0};
  sim::FlightOptions options;
  options.duration_s = 8.0;
  auto maxDescent = [&](const OnboardConfig& config) {
    const auto r = sim::fly(c, config, mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
    double worst = 0.0;
    for (const auto& row : r.log) worst = std::max(worst, -row.truth.v_N_mps.z());
    EXPECT_LT(r.log.back().true_error_m, 0.05);  // and it arrives
    return worst;
  };
  OnboardConfig bounded = controllerPreset("baseline");
  bounded.mpc.vz_bound.enabled = true;  // the default weight, 1e5: measured 0.61 m/s at 2e4, 0.525 at 1e5, 0.511 at 1e6
  bounded.mpc.vz_bound.max_mps = 0.5;
  const double free = maxDescent(controllerPreset("baseline")), held = maxDescent(bounded);
  std::printf("fastest descent: %.3f m/s unbounded, %.3f m/s with the 0.5 m/s bound\n", free, held);
  EXPECT_GT(free, 2.0);
  EXPECT_LT(held, 0.55);
  EXPECT_GT(held, 0.45);
}

// The paper's closed loop as it was before the onboard controller, written out: the MPC on
// the newest measurement and the filtered IMU, the window at t. The baseline preset through
// sim::fly must fly it bit for bit (the same commands and the same truth at every step), in
// the realistic profile (delays, dropouts, outliers) and in the paper's.
TEST(OnboardConfig, TheBaselinePresetFliesThePapersLoopBitForBit) {
  for (const char* profile : {"paper", "realistic"}) {
    sim::SimulatorConfig c = sim::loadSimulatorConfig(profile, "", {{"seed", "5"}});
    c.motion.type = "circle";
    c.motion.yaw_rate_radps = 0.71;
    const mpc::FixedPointWindow window({-1.0, 0.0, 1.0});
    sim::FlightOptions options;
    options.duration_s = 3.0;
    const OnboardConfig baseline = controllerPreset("baseline");
    const sim::FlightResult flown = sim::fly(c, baseline, window, options);
    c.initial_position_N_m = window.at(0.0, false).p_N_m;  // what fly does with start_from_reference
    c.initial_velocity_N_mps = window.at(0.0, false).v_N_mps;
    ASSERT_TRUE(c.start_from_reference);
    sim::Simulator simulator(c, options.duration_s);
    mpc::Controller controller(baseline.mpc);
    std::vector<mpc::StageReference> references(controller.horizon() + 1);
    ASSERT_EQ(flown.log.size(), 300u);
    for (std::size_t i = 0; i < flown.log.size(); ++i) {
      const double t = simulator.time_s();
      const mpc::RelativeState truth = simulator.trueRelativeState();
      simulator.pollMeasurements();
      const mpc::RelativeState estimate = simulator.newestMeasurement().state;
      const mpc::FrameMotion imu = simulator.imu().filtered();
      window.fill(t, baseline.mpc.step_s, baseline.mpc.feedforward, references);
      mpc::SolveInfo info;
      const mpc::Command command = controller.step(t, estimate, imu, references, info);
      ASSERT_EQ(flown.log[i].t_s, t) << profile << " step " << i;
      ASSERT_EQ(flown.log[i].truth.toVector(), truth.toVector()) << profile << " step " << i;
      ASSERT_EQ(flown.log[i].command.toVector(), command.toVector()) << profile << " step " << i;
      simulator.submit(command);
      simulator.advance(options.control_period_s);
    }
  }
}

TEST(EstimatorInTheLoop, ALateEstimateFliesOnTheEstimator) {
  // 0.3 s of estimate latency: the paper's loop diverges (issue 13: 250 m); the estimator
  // predicts over it.
  sim::SimulatorConfig c = sim::loadSimulatorConfig("paper", "", {{"localisation.latency_s", "0.3"}});
  c.motion.type = "circle";
  sim::FlightOptions options;
  options.duration_s = 10.0;
  options.keep_log = false;
  const auto baseline = sim::fly(c, controllerPreset("baseline"), mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
  OnboardConfig config = withEstimator();
  // The paper profile's vehicle has no drag, and the controller models the vehicle it flies.
  const auto onboard = sim::fly(c, config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
  EXPECT_EQ(baseline.outcome.outcome, sim::FlightOutcome::kDiverged);
  EXPECT_EQ(onboard.outcome.outcome, sim::FlightOutcome::kCompleted);
  EXPECT_LT(onboard.mean_true_error_m, 0.08);  // measured 0.054 m: within a few cm
}

}  // namespace
}  // namespace coni::onboard
