// The realistic effects, each against an independent truth: drag against its closed-form
// velocity, the delay against the step it must apply at, the skids at rest against the
// spring's compression, the lever-arm IMU against finite differences of the point's world
// path, the Gauss-Markov noise against its autocorrelation, outliers and dropouts against
// their rates; profiles, and determinism per seed with independent streams.
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {
namespace {

mpc::Command hoverCommand() {
  mpc::Command c;
  c.thrust_mps2 = kGravity_mps2;
  return c;
}

QuadrotorConfig idealQuadrotor() {
  QuadrotorConfig q;
  q.mode = "ideal";
  return q;
}

TEST(Drag, LevelHoverInAConstantWindApproachesItExponentially) {
  // Level, thrust = g: horizontally only rotor drag acts, a = -kx (v - w), so
  // v(t) = w (1 - exp(-kx t)) exactly; RK4 at 1 ms is exact to ~1e-13 here.
  vehicles::VehicleDescription vehicle;
  vehicle.drag.rotor_drag_B_per_s = {0.5, 0.3, 0.0};
  Quadrotor quadrotor(idealQuadrotor(), vehicle, QuadrotorState{});
  Environment environment;
  environment.wind_W_mps = {3.0, -2.0, 0.0};
  for (int k = 0; k < 2000; ++k) quadrotor.step(hoverCommand(), 0.001, environment);
  const double t = 2.0;
  EXPECT_NEAR(quadrotor.state().velocity_W_mps.x(), 3.0 * (1.0 - std::exp(-0.5 * t)), 1e-10);
  EXPECT_NEAR(quadrotor.state().velocity_W_mps.y(), -2.0 * (1.0 - std::exp(-0.3 * t)), 1e-10);
  EXPECT_NEAR(quadrotor.state().position_W_m.x(), 3.0 * (t - (1.0 - std::exp(-0.5 * t)) / 0.5), 1e-10);
}

TEST(Drag, FreeFallReachesTheClosedFormTerminalVelocity) {
  // No thrust, level: g = kz v + c v^2 at terminal speed, v = (-kz + sqrt(kz^2 + 4 c g)) / (2c).
  vehicles::VehicleDescription vehicle;
  vehicle.drag.rotor_drag_B_per_s = {0.0, 0.0, 0.3};
  vehicle.drag.body_drag_per_m = 0.05;
  QuadrotorState start;
  start.position_W_m.z() = 1e4;
  Quadrotor quadrotor(idealQuadrotor(), vehicle, start);
  mpc::Command off;
  off.thrust_mps2 = 0.0;
  for (int k = 0; k < 60000; ++k) quadrotor.step(off, 0.001);
  const double kz = 0.3, c = 0.05, terminal = (-kz + std::sqrt(kz * kz + 4.0 * c * kGravity_mps2)) / (2.0 * c);
  EXPECT_NEAR(-quadrotor.state().velocity_W_mps.z(), terminal, 1e-6);
  EXPECT_GT(terminal, 10.0);  // and it is far from free fall's 589 m/s after 60 s
}

TEST(Delay, TheCommandAppliesExactlyAfterItsDelay) {
  // Ideal mode: the body rate is the applied command's. 4.6 ms of computation (no spread)
  // and 2 ms of transport are 6.6 ms: 7 steps of 1 ms.
  SimulatorConfig config;
  config.quadrotor.mode = "ideal";
  config.delay.computation_enabled = true;
  config.delay.computation_mean_s = 0.0046;
  config.delay.computation_sd_s = 0.0;
  config.delay.transport_s = 0.002;
  Simulator simulator(config);
  simulator.advance(hoverCommand(), 0.0);
  mpc::Command turn = hoverCommand();
  turn.rate_B_radps = {0.0, 0.0, 1.0};
  simulator.submit(turn);
  EXPECT_NEAR(simulator.lastCommandDelay_s(), 0.0066, 1e-15);
  for (int k = 1; k <= 7; ++k) {
    simulator.advance(0.001);
    EXPECT_EQ(simulator.quadrotor().rate_B_radps.z(), 0.0) << "step " << k;
  }
  simulator.advance(0.001);  // the 8th step starts at 7 ms: the new command acts over it
  EXPECT_EQ(simulator.quadrotor().rate_B_radps.z(), 1.0);
}

TEST(Delay, ComputationDelayFollowsThePapersSolveTime) {
  // Clipped to [2, 10] ms the draws keep the paper's 4.58 +- 1.2 ms (clipping moves the mean
  // by under 0.01 ms); 20000 draws give a standard error of 0.008 ms.
  SimulatorConfig config;
  config.delay.computation_enabled = true;
  config.delay.computation_min_s = 0.002;
  Simulator simulator(config);
  double sum = 0.0, sum_squares = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    simulator.submit(hoverCommand());
    sum += simulator.lastCommandDelay_s();
    sum_squares += simulator.lastCommandDelay_s() * simulator.lastCommandDelay_s();
  }
  const double mean = sum / n, sd = std::sqrt(sum_squares / n - mean * mean);
  EXPECT_NEAR(mean, 0.00458, 5e-5);
  EXPECT_NEAR(sd, 0.0012, 6e-5);
}

SimulatorConfig onTheDeck() {
  SimulatorConfig config;
  config.motion.type = "still";
  config.contact.enabled = true;
  config.contact.skid_half_x_m = config.contact.skid_half_y_m = 0.07;
  config.contact.skid_height_m = 0.04;
  config.initial_position_N_m = {0.0, 0.0, 0.1};
  return config;
}

TEST(Contact, TheQuadrotorRestsOnItsSkids) {
  // Motors off, dropped from 6 cm: it comes to rest with each skid's spring carrying a
  // quarter of the weight, 0.5918 * 9.81 / (4 * 5000) = 0.29 mm of compression.
  const SimulatorConfig config = onTheDeck();
  Simulator simulator(config);
  mpc::Command off;
  off.thrust_mps2 = 0.0;
  simulator.advance(off, 3.0);
  const mpc::RelativeState truth = simulator.trueRelativeState();
  const double compression = config.vehicle.mass_kg * kGravity_mps2 / (4.0 * config.contact.stiffness_N_per_m);
  EXPECT_NEAR(truth.p_N_m.z(), config.contact.skid_height_m - compression, 1e-7);
  EXPECT_LT(truth.v_N_mps.norm(), 1e-6);
  EXPECT_LT(rotationAngleBetween(truth.q_NB, Eigen::Quaterniond::Identity()), 1e-6);
  EXPECT_NEAR(simulator.quadrotor().contact_force_N, config.vehicle.mass_kg * kGravity_mps2, 1e-4);
}

TEST(Contact, RestsOnARollingDeckWithoutSliding) {
  // Friction 0.6 holds it on a deck rolling 0.05 rad: tan(0.05) is far below 0.6, so the
  // skids stay where they landed (to the sub-millimetre creep of the smoothed friction).
  SimulatorConfig config = onTheDeck();
  config.motion.type = "deck";
  config.motion.speed_mps = 0.0;
  config.motion.yaw_rate_radps = 0.0;
  config.motion.deck.roll_amplitude_rad = 0.05;
  config.motion.deck.pitch_amplitude_rad = 0.0;
  config.motion.deck.heave_amplitude_m = 0.0;
  Simulator simulator(config);
  mpc::Command off;
  off.thrust_mps2 = 0.0;
  simulator.advance(off, 1.0);
  const Eigen::Vector3d settled = simulator.trueRelativeState().p_N_m;
  simulator.advance(off, 6.0);
  EXPECT_LT((simulator.trueRelativeState().p_N_m - settled).head<2>().norm(), 2e-3);
  EXPECT_NEAR(simulator.trueRelativeState().p_N_m.z(), config.contact.skid_height_m, 1e-3);
}

TEST(Contact, TouchdownIsTheFirstSkidContactAndLandsOnThePad) {
  // Hold a point 5 cm into the pad from a metre above it: the flight ends the step a skid
  // first reaches the deck, at the pad centre and slowly: landed.
  SimulatorConfig config = onTheDeck();
  config.initial_position_N_m = {0.0, 0.0, 1.0};
  config.start_from_reference = false;
  FlightOptions options;
  options.duration_s = 8.0;
  options.stop_at_touchdown = true;
  const FlightResult r = flyPaperLoop(config, mpc::FixedPointWindow({0.0, 0.0, -0.01}), options);
  ASSERT_EQ(r.metrics.outcome.outcome, FlightOutcome::kLanded) << r.metrics.outcome.reason;
  ASSERT_GE(r.log.size(), 2u);
  auto lowestSkid = [&](const FlightLogRow& row) {
    double lowest = 1e9;
    for (int k = 0; k < 4; ++k) lowest = std::min(lowest, (row.truth.p_N_m + row.truth.q_NB * config.contact.skid_B_m(k)).z());
    return lowest;
  };
  EXPECT_LE(lowestSkid(r.log.back()), 0.0);
  EXPECT_GT(lowestSkid(r.log[r.log.size() - 2]), 0.0);
  EXPECT_TRUE(r.metrics.touchdown.on_pad);
  EXPECT_LT(r.metrics.touchdown.position_error_m, 0.05);
}

TEST(Contact, ADeckContactOffThePadIsAGroundStrike) {
  SimulatorConfig config = onTheDeck();
  config.initial_position_N_m = {2.0, 0.0, 1.0};
  config.start_from_reference = false;
  FlightOptions options;
  options.duration_s = 8.0;
  options.stop_at_touchdown = true;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPointWindow({2.0, 0.0, -0.3}), options).metrics;
  EXPECT_EQ(m.outcome.outcome, FlightOutcome::kGroundStrike) << m.outcome.reason;
  EXPECT_FALSE(m.touchdown.on_pad);
}

TEST(GroundEffect, ThrustGainFollowsCheesemanBennett) {
  GroundEffectConfig g;
  g.enabled = true;
  g.rotor_radius_m = 0.1;
  EXPECT_NEAR(g.gain(0.1), 1.0 / (1.0 - 1.0 / 16.0), 1e-15);
  EXPECT_NEAR(g.gain(0.01), 1.0 / (1.0 - 0.25), 1e-15);  // held at h = R / 2 closer in
  EXPECT_LT(g.gain(2.0) - 1.0, 1e-3);                     // nothing at flight height
  g.enabled = false;
  EXPECT_EQ(g.gain(0.1), 1.0);
}

TEST(TargetImu, LeverArmReadsTheExactKinematicsOfItsPoint) {
  // The point r fixed in N: its world path t_N + R_WN r, differentiated twice by central
  // differences (error ~ h^2 |p''''| ~ 1e-8), gives f = R_NW (p'' - g).
  MotionConfig motion;
  motion.type = "deck";
  motion.deck.roll_amplitude_rad = 0.3;
  motion.deck.pitch_amplitude_rad = 0.2;
  TargetMotion target(motion, 1);
  const Eigen::Vector3d r{0.3, -0.2, 0.5};
  for (double t : {3.0, 7.3, 11.1}) {
    const double h = 1e-4;
    auto point = [&](double time) {
      const TargetState s = target.at(time);
      return Eigen::Vector3d(s.position_W_m + s.q_WN * r);
    };
    const Eigen::Vector3d accel = (point(t + h) - 2.0 * point(t) + point(t - h)) / (h * h);
    const TargetState s = target.at(t);
    const Eigen::Vector3d expected = s.q_WN.conjugate() * (accel - gravity_W());
    const mpc::FrameMotion imu = TargetImu::exactAt(s, r);
    EXPECT_LT((imu.specific_force_N_mps2 - expected).norm(), 2e-5) << "t = " << t;
    EXPECT_GT((imu.specific_force_N_mps2 - s.exactImu().specific_force_N_mps2).norm(), 0.01);  // the arm matters here
  }
}

TEST(TargetImu, BiasScaleAndMisalignmentActAsConfigured) {
  ImuConfig config;
  config.accel_noise_mps2 = config.gyro_noise_radps = 0.0;
  config.filter_window = 1;
  config.misalignment_rad = {0.0, 0.0, 0.1};
  config.accel_scale_error = {0.01, 0.0, -0.02};
  config.accel_bias_mps2 = {0.05, 0.0, 0.0};
  config.gyro_bias_radps = {0.0, 0.0, 0.003};
  TargetImu imu(config, 1);
  TargetState truth;
  truth.rate_N_radps = {0.0, 0.0, 0.5};
  imu.sample(truth);
  // f = (0, 0, g) and Omega along z: turning about z leaves them; scale and bias then act.
  EXPECT_NEAR(imu.raw().specific_force_N_mps2.z(), kGravity_mps2 * 0.98, 1e-12);
  EXPECT_NEAR(imu.raw().specific_force_N_mps2.x(), 0.05, 1e-12);
  EXPECT_NEAR(imu.raw().rate_N_radps.z(), 0.503, 1e-12);
  truth.acceleration_W_mps2 = {1.0, 0.0, 0.0};
  imu.sample(truth);
  // An x acceleration read in axes turned 0.1 rad about z: (cos 0.1, -sin 0.1) of it.
  EXPECT_NEAR(imu.raw().specific_force_N_mps2.x(), 1.01 * std::cos(0.1) + 0.05, 1e-12);
  EXPECT_NEAR(imu.raw().specific_force_N_mps2.y(), -std::sin(0.1), 1e-12);
}

TEST(TargetImu, LatencyDeliversTheSampleThatLongAfter) {
  ImuConfig config;
  config.accel_noise_mps2 = config.gyro_noise_radps = 0.0;
  config.filter_window = 1;
  config.latency_s = 0.02;  // 4 samples at 200 Hz
  TargetImu imu(config, 1);
  TargetState truth;
  for (int k = 0; k < 20; ++k) {
    truth.time_s = k / config.rate_hz;
    truth.rate_N_radps.z() = k;
    imu.sample(truth);
    EXPECT_EQ(imu.filtered().rate_N_radps.z(), std::max(0, k - 4)) << k;
  }
}

// Sample autocorrelation of a scalar series at a lag.
double autocorrelation(const std::vector<double>& x, int lag) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= x.size();
  double c0 = 0.0, c = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) c0 += (x[i] - mean) * (x[i] - mean);
  for (std::size_t i = 0; i + lag < x.size(); ++i) c += (x[i] - mean) * (x[i + lag] - mean);
  return (c / (x.size() - lag)) / (c0 / x.size());
}

TEST(RelativeEstimate, CorrelatedNoiseHasItsSigmaAndExponentialAutocorrelation) {
  // 50 Hz, tau 0.5 s: a = exp(-0.04) per sample. 4e5 samples are about 8000 independent
  // ones: the sigma's standard error is 0.8 %, an autocorrelation's about 0.011.
  LocalisationConfig config;
  config.position_m = config.velocity_mps = config.attitude_rad = 0.0;
  config.rate_hz = 50.0;
  config.correlated.position_m = 0.1;
  config.correlated.time_constant_s = 0.5;
  SimulatedLocalisation estimator(config, 3);
  const mpc::RelativeState truth;
  std::vector<double> x;
  RelativeMeasurement m;
  double sum_squares = 0.0;
  for (int k = 0; k < 400000; ++k) {
    ASSERT_TRUE(estimator.measureNow(0.02 * k, truth, 0, 0.0, m));
    x.push_back(m.state.p_N_m.x());
    sum_squares += m.state.p_N_m.y() * m.state.p_N_m.y();
  }
  EXPECT_NEAR(std::sqrt(sum_squares / x.size()), 0.1, 0.005);
  for (int lag : {1, 10, 25, 50}) EXPECT_NEAR(autocorrelation(x, lag), std::exp(-0.02 * lag / 0.5), 0.04) << "lag " << lag;
}

TEST(RelativeEstimate, OutliersAndDropoutsComeAtTheirRates) {
  // 1e5 draws: a rate's standard error is sqrt(p (1 - p) / n) <= 0.001; 5 of them allowed.
  LocalisationConfig config;
  config.position_m = config.velocity_mps = config.attitude_rad = 0.0;
  config.rate_hz = 50.0;
  config.outlier_probability = 0.05;
  config.outlier_m = 0.7;
  config.dropout_probability = 0.1;
  SimulatedLocalisation estimator(config, 11);
  const mpc::RelativeState truth;
  int outliers = 0, dropped = 0, n = 100000;
  RelativeMeasurement m;
  for (int k = 0; k < n; ++k) {
    if (!estimator.measureNow(0.02 * k, truth, 0, 0.0, m)) {
      ++dropped;
      continue;
    }
    if (m.outlier) {
      ++outliers;
      EXPECT_NEAR(m.state.p_N_m.norm(), 0.7, 1e-12);
    } else {
      EXPECT_EQ(m.state.p_N_m.norm(), 0.0);
    }
  }
  EXPECT_NEAR(dropped / double(n), 0.1, 0.005);
  EXPECT_NEAR(outliers / double(n - dropped), 0.05, 0.0035);
}

TEST(RelativeEstimate, MeasurementsArriveAtTheirRateAndLatencyWithTheirStamps) {
  SimulatorConfig config;
  config.localisation.rate_hz = 50.0;
  config.localisation.latency_s = 0.03;
  Simulator simulator(config);
  std::vector<RelativeMeasurement> all;
  for (int k = 0; k < 100; ++k) {
    simulator.advance(hoverCommand(), 0.01);
    for (const auto& m : simulator.pollMeasurements()) {
      all.push_back(m);
      EXPECT_NEAR(m.arrival_s - m.stamp_s, 0.03, 1e-12);
      EXPECT_LE(m.arrival_s, simulator.time_s() + 1e-9);
      EXPECT_GT(m.arrival_s, simulator.time_s() - 0.01 - 1e-9);  // delivered at the first poll after arrival
    }
  }
  ASSERT_GT(all.size(), 40u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_NEAR(all[i].stamp_s - all[i - 1].stamp_s, 0.02, 1e-12);
}

TEST(Wind, GustsHaveTheirSigmaAndCorrelationTime) {
  // dt 0.01, tau 0.5: 1e6 steps are about 1e4 independent samples (sigma's s.e. 0.7 %).
  GaussMarkov3 gusts({0.5, 0.5, 0.25}, {0.5, 0.5, 0.2}, 0.01, 9);
  std::vector<double> x;
  Eigen::Vector3d sum_squares = Eigen::Vector3d::Zero();
  for (int k = 0; k < 1000000; ++k) {
    const Eigen::Vector3d& g = gusts.step();
    x.push_back(g.x());
    sum_squares += g.cwiseProduct(g);
  }
  const Eigen::Vector3d sigma = (sum_squares / x.size()).cwiseSqrt();
  EXPECT_NEAR(sigma.x(), 0.5, 0.02);
  EXPECT_NEAR(sigma.y(), 0.5, 0.02);
  EXPECT_NEAR(sigma.z(), 0.25, 0.01);
  EXPECT_NEAR(autocorrelation(x, 50), std::exp(-1.0), 0.03);  // one time constant
}

TEST(Profiles, EachLoadsAndPaperIsTheDefaults) {
  for (const std::string& name : simulatorProfileNames()) EXPECT_NO_THROW(loadSimulatorConfig(name, "", {})) << name;
  auto yaml = [](SimulatorConfig c) {
    YamlConfigWriter w;
    c.visit(w);
    return w.text();
  };
  const SimulatorConfig defaults;  // named: GCC 12 warns falsely on a temporary here
  EXPECT_EQ(yaml(loadSimulatorConfig("paper", "", {})), yaml(defaults));
  EXPECT_EQ(yaml(loadSimulatorConfig("", "", {})), yaml(defaults));
  const SimulatorConfig ideal = loadSimulatorConfig("ideal", "", {});
  EXPECT_EQ(ideal.localisation.position_m, 0.0);
  EXPECT_EQ(ideal.imu.gyro_noise_radps, 0.0);
  const SimulatorConfig r = loadSimulatorConfig("realistic", "", {{"seed", "4"}});
  EXPECT_TRUE(r.vehicle.drag.any() && r.wind.enabled() && r.mismatch.enabled() && r.rate_gyro.enabled() && r.delay.enabled());
  EXPECT_TRUE(r.ground_effect.enabled && r.contact.enabled && r.localisation.rate_hz > 0.0 && r.imu.lever_arm_N_m.any());
  EXPECT_EQ(r.seed, 4u);  // the overrides come last
  EXPECT_THROW(loadSimulatorConfig("heroic", "", {}), InputError);
  // A file's YAML read once and given as text loads as the file does, over each profile.
  const SimulatorConfig from_text = loadSimulatorConfigText("realistic", "seed: 7\nimu: {filter_window: 3}\n", "sim.yaml", {{"seed", "8"}});
  EXPECT_EQ(from_text.seed, 8u);
  EXPECT_EQ(from_text.imu.filter_window, 3);
  EXPECT_TRUE(from_text.vehicle.drag.any());
  try {
    loadSimulatorConfigText("paper", "imu: {filter_windo: 3}\n", "sim.yaml", {});
    ADD_FAILURE() << "an unknown key was read";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("sim.yaml:1", 0), 0u) << e.what();
  }
}

FlightResult realisticFlight(const std::vector<ConfigOverride>& overrides, double seconds) {
  const SimulatorConfig config = loadSimulatorConfig("realistic", "", overrides);
  FlightOptions options;
  options.duration_s = seconds;
  SimulatorConfig c = config;
  c.motion.type = "circle";
  return flyPaperLoop(c, mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
}

TEST(Realistic, SameSeedSameLogByteForByte) {
  const auto a = realisticFlight({}, 1.0), b = realisticFlight({}, 1.0), c = realisticFlight({{"seed", "2"}}, 1.0);
  auto bytes = [](FlightResult r) {
    for (auto& row : r.log) row.info.time_us = row.input_time_us = row.step_time_us = 0.0;  // wall times: the columns that differ between runs
    return formatFlightLog(r.log);
  };
  EXPECT_EQ(bytes(a), bytes(b));
  EXPECT_NE(bytes(a), bytes(c));
}

TEST(Realistic, SwitchingOneEffectOffDoesNotShiftAnothersDraws) {
  // The target's motion does not depend on the quadrotor, so its IMU's draws can be compared
  // sample by sample with the wind, the rate gyro and the estimate's outliers off.
  auto imuTrace = [](const std::vector<ConfigOverride>& overrides) {
    Simulator simulator(loadSimulatorConfig("realistic", "", overrides));
    std::vector<double> trace;
    for (int k = 0; k < 200; ++k) {
      simulator.advance(hoverCommand(), 0.01);
      simulator.pollMeasurements();
      trace.push_back(simulator.imu().raw().specific_force_N_mps2.x());
      trace.push_back(simulator.imu().raw().rate_N_radps.y());
    }
    return trace;
  };
  EXPECT_EQ(imuTrace({}), imuTrace({{"wind.mean_W_mps", "[0,0,0]"}, {"wind.gust_sigma_W_mps", "[0,0,0]"},
                                    {"rate_gyro.noise_radps", "0"}, {"localisation.outlier_probability", "0"}}));
  // The estimate's white noise with outliers on and off: equal wherever no outlier was drawn.
  LocalisationConfig config;
  config.rate_hz = 50.0;
  config.outlier_probability = 0.2;
  config.dropout_probability = 0.1;
  LocalisationConfig quiet = config;
  quiet.outlier_probability = 0.0;
  quiet.dropout_probability = 0.0;
  SimulatedLocalisation a(config, 5), b(quiet, 5);
  RelativeMeasurement ma, mb;
  int compared = 0;
  for (int k = 0; k < 1000; ++k) {
    const bool kept = a.measureNow(0.02 * k, mpc::RelativeState{}, 0, 0.0, ma);
    b.measureNow(0.02 * k, mpc::RelativeState{}, 0, 0.0, mb);
    if (!kept || ma.outlier) continue;
    EXPECT_EQ(ma.state.p_N_m, mb.state.p_N_m);
    ++compared;
  }
  EXPECT_GT(compared, 600);
}

}  // namespace
}  // namespace coni::sim
