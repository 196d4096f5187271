// The relative-state estimator against the world-frame simulator's truth: it removes the
// measurement latency, beats the raw measurement under noise, rejects outliers, rides out a
// dropout, never lets a non-finite value through, resets itself when it diverges, and is
// deterministic. And its pieces: the error-state transition against finite differences, the
// chi-square gate's quantile against tables, the roll-back against in-order fusion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <numbers>

#include "coni/common/config.hpp"
#include "estimation_harness.hpp"

namespace coni::estimation {
namespace {

using testing::errorsAfter;
using testing::FlightSample;
using testing::FlightSetup;
using testing::fly;
using testing::rms;

double maxOf(const std::vector<double>& values) { return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end()); }

FlightSetup noiselessFlight(const std::string& frame_source) {
  FlightSetup setup;
  setup.simulator = testing::circlingTarget("ideal");
  setup.simulator.imu.accel_noise_mps2 = 0.0;
  setup.simulator.imu.gyro_noise_radps = 0.0;
  setup.localisation.latency_s = 0.05;
  setup.estimator.frame_source = frame_source;
  setup.duration_s = 4.0;
  return setup;
}

// The paper's sigmas on the estimate and on the IMU, the rate loop flying, 50 Hz measurements.
FlightSetup noisyFlight(double latency_s) {
  FlightSetup setup;
  setup.simulator = testing::circlingTarget("rate-loop");
  setup.localisation.latency_s = latency_s;
  setup.localisation.position_sigma_m = 0.025;
  setup.localisation.velocity_sigma_mps = 0.025;
  setup.localisation.attitude_sigma_rad = 0.044;
  setup.duration_s = 5.0;
  return setup;
}

// ---- pieces ---------------------------------------------------------------------------

TEST(EstimatorConfig, DefaultsValidateAndEveryFieldRoundTripsThroughYaml) {
  EstimatorConfig config;
  EXPECT_NO_THROW(validateConfig(config));
  const std::string yaml = defaultsAsYaml<EstimatorConfig>();
  EXPECT_NE(yaml.find("max_extrapolation_s"), std::string::npos);
  EXPECT_NE(yaml.find("beta_rate_noise_radps3_rthz"), std::string::npos);
  // The forward delay is an input beside the config (the constructor's), not a key of it; the
  // writer prints each key's declared range after its doc.
  EXPECT_EQ(yaml.find("forward_delay_s"), std::string::npos);
  EXPECT_NE(yaml.find("gate_probability: 0.9995  # chi-square gate: the share of consistent measurements it accepts; 1 turns "
                      "it off; in [0.9, 1]"),
            std::string::npos)
      << yaml;
  EstimatorConfig read;
  read.gate_probability = 0.95;  // overwritten by the document
  YamlConfigReader reader = YamlConfigReader::fromString(yaml, "defaults");
  read.visit(reader);
  reader.finish();
  EXPECT_EQ(read.gate_probability, config.gate_probability);
}

TEST(EstimatorConfig, RefusesValuesThatMakeNoSenseNamingTheField) {
  auto message = [](auto change) {
    EstimatorConfig config;
    change(config);
    try {
      validateConfig(config);  // the declared ranges, then the rules
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([](EstimatorConfig& c) { c.position_sigma_m = 0.0; }).find("position_sigma_m"), std::string::npos);
  EXPECT_NE(message([](EstimatorConfig& c) { c.gate_probability = 0.5; }).find("gate_probability"), std::string::npos);
  EXPECT_NE(message([](EstimatorConfig& c) { c.imu_history = 1000000; }).find("imu_history"), std::string::npos);
  EXPECT_NE(message([](EstimatorConfig& c) { c.frame_source = "smoothed"; }).find("frame_source"), std::string::npos);
  EXPECT_NE(message([](EstimatorConfig& c) {
              c.imu_latency_s = 0.2;
              c.max_extrapolation_s = 0.15;
            }).find("max_extrapolation_s"),
            std::string::npos);
  EXPECT_NE(message([](EstimatorConfig& c) { c.frame.gyro_sigma_radps = -1.0; }).find("frame.gyro_sigma_radps"),
            std::string::npos);
  EXPECT_THROW(RelativeStateEstimator([] {
                 EstimatorConfig c;
                 c.max_step_s = 1.0;
                 return c;
               }()),
               InputError);
  // The inputs beside the config: the forward delay (and the extrapolation it needs), the drag.
  const auto inputError = [](double forward_delay_s, const Eigen::Vector3d& drag) {
    try {
      RelativeStateEstimator estimator(EstimatorConfig{}, forward_delay_s, drag);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(inputError(std::nan(""), Eigen::Vector3d::Zero()).find("forward delay"), std::string::npos);
  EXPECT_NE(inputError(0.3, Eigen::Vector3d::Zero()).find("max_extrapolation_s"), std::string::npos);  // 0.25 s by default
  EXPECT_NE(inputError(0.02, Eigen::Vector3d::Constant(3.0)).find("rotor drag"), std::string::npos);
  EXPECT_EQ(inputError(0.02, Eigen::Vector3d::Constant(0.5)), "accepted");
}

TEST(ChiSquare, QuantilesMatchTheTables) {
  // Standard table values (Abramowitz and Stegun 26.8), to their printed digits.
  EXPECT_NEAR(chiSquareQuantile(1, 0.95), 3.841, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(2, 0.99), 9.210, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(3, 0.95), 7.815, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(6, 0.999), 22.458, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(9, 0.99), 21.666, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(9, 0.999), 27.877, 1e-3);
  for (int dof : {1, 6, 9}) EXPECT_NEAR(chiSquareCdf(dof, chiSquareQuantile(dof, 0.9995)), 0.9995, 1e-12);
}

// A random state, input and frame, bias included, for the Jacobian checks.
struct RandomCase {
  FilterState state;
  mpc::InputVector u;
  mpc::FrameMotion frame;
};

RandomCase randomCase(RandomStream& random) {
  RandomCase c;
  mpc::RelativeState x;
  x.p_N_m = random.gaussian3(1.5);
  x.v_N_mps = random.gaussian3(1.0);
  x.q_NB = quaternionFromRotationVector(random.gaussian3(0.8));
  c.state.x = x.toVector();
  c.state.bias_N_mps2 = random.gaussian3(0.3);
  c.state.world_bias_N_mps2 = random.gaussian3(0.3);
  c.u << 9.81 + random.gaussian(2.0), random.gaussian3(1.0);
  c.frame.specific_force_N_mps2 = Eigen::Vector3d(0.0, 0.0, 9.81) + random.gaussian3(1.0);
  c.frame.rate_N_radps = random.gaussian3(0.6);
  c.frame.angular_accel_N_radps2 = random.gaussian3(0.5);
  return c;
}

TEST(ErrorState, InjectAndErrorBetweenAreInverse) {
  RandomStream random(5);
  for (int trial = 0; trial < 20; ++trial) {
    const FilterState s = randomCase(random).state;
    ErrorVector e;
    e << random.gaussian3(0.3), random.gaussian3(0.3), random.gaussian3(0.5), random.gaussian3(0.1), random.gaussian3(0.1);
    EXPECT_LT((errorBetween(s, inject(s, e)) - e).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ErrorState, TransitionMatchesCentralDifferencesOfTheStep) {
  // The p, v, dtheta columns are mpc's exact RK4 sensitivity in error coordinates: central
  // differences (eps 1e-6, truncation ~1e-12) agree to 1e-7. The bias columns are the
  // trapezoid rule on a 5 ms step: their error is O(h^3 |F|^2) with |F| ~ 2 here, below 1e-6
  // (against entries of size h = 5e-3).
  RandomStream random(11);
  const double h = 0.005, eps = 1e-6;
  double worst_state = 0.0, worst_bias = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const RandomCase c = randomCase(random);
    ErrorMatrix Phi;
    const FilterState next = predictStep(c.state, c.u, c.frame, h, &Phi);
    for (int i = 0; i < kErrorSize; ++i) {
      ErrorVector e = ErrorVector::Zero();
      e(i) = eps;
      const ErrorVector plus = errorBetween(next, predictStep(inject(c.state, e), c.u, c.frame, h));
      const ErrorVector minus = errorBetween(next, predictStep(inject(c.state, -e), c.u, c.frame, h));
      const double error = ((plus - minus) / (2.0 * eps) - Phi.col(i)).cwiseAbs().maxCoeff();
      (i < 9 ? worst_state : worst_bias) = std::max(i < 9 ? worst_state : worst_bias, error);
    }
  }
  EXPECT_LT(worst_state, 1e-7);
  EXPECT_LT(worst_bias, 1e-6);
}

// ---- (a) latency removed on a noiseless flight -----------------------------------------

TEST(Estimator, NoiselessFlightMatchesTheTruthAtTheAskedTimeWhileTheRawEstimateLags) {
  // Exact IMU at 200 Hz, exact commands, exact measurements 50 ms late: with the raw frame the
  // prediction is RK4 on linearly interpolated exact samples, errors ~1e-7 m; the raw estimate
  // is off by (its age) x (speed) to first order.
  const std::vector<FlightSample> samples = fly(noiselessFlight("raw"));
  double worst_p = 0.0, worst_v = 0.0, worst_q = 0.0;
  int lag_checked = 0;
  for (const FlightSample& s : samples) {
    if (s.t_s < 0.1) continue;  // the first measurement arrives at 0.05 s
    EXPECT_EQ(s.output.status, EstimatorStatus::kTracking) << s.t_s;
    EXPECT_DOUBLE_EQ(s.output.t_s, s.t_s);
    worst_p = std::max(worst_p, (s.output.state.p_N_m - s.truth.p_N_m).norm());
    worst_v = std::max(worst_v, (s.output.state.v_N_mps - s.truth.v_N_mps).norm());
    worst_q = std::max(worst_q, rotationAngleBetween(s.output.state.q_NB, s.truth.q_NB));
    const double age = s.t_s - s.raw_stamp_s;
    const double expected = age * s.truth_now.v_N_mps.norm();
    const double raw_error = (s.raw.p_N_m - s.truth_now.p_N_m).norm();
    // Second order: age^2 / 2 |a| with |a| < 2 m/s^2 and age <= 70 ms is below 5 mm.
    EXPECT_NEAR(raw_error, expected, 0.005) << s.t_s;
    lag_checked += expected > 0.02;
  }
  std::printf("noiseless, raw frame: worst |p| %.2e m, |v| %.2e m/s, angle %.2e rad\n", worst_p, worst_v, worst_q);
  EXPECT_GT(lag_checked, 100);  // the raw estimate is centimetres off most of the time
  EXPECT_LT(worst_p, 1e-5);
  EXPECT_LT(worst_v, 1e-5);
  EXPECT_LT(worst_q, 1e-5);
}

TEST(Estimator, NoiselessFlightWithTheFilteredFrameIsWithinItsCurvatureLag) {
  // The frame filter follows a ramp in Omega exactly but lags its curvature by
  // (1 - a) h^2 / b Omega_ddot (0.03 s^2 by default): during the target's 2 s speed-up
  // (Omega_ddot up to 0.7 rad/s^3) Omega is off by up to 0.02 rad/s, which reaches v as
  // Omega x p, mm/s; a second after the speed-up (the filter's memory) the error vanishes.
  const std::vector<FlightSample> samples = fly(noiselessFlight("filtered"));
  double worst_ramp = 0.0, worst_steady = 0.0, worst_v_ramp = 0.0;
  for (const FlightSample& s : samples) {
    if (s.t_s < 0.1) continue;
    const double error = (s.output.state.p_N_m - s.truth.p_N_m).norm();
    if (s.t_s < 3.0) {
      worst_ramp = std::max(worst_ramp, error);
      worst_v_ramp = std::max(worst_v_ramp, (s.output.state.v_N_mps - s.truth.v_N_mps).norm());
    } else {
      worst_steady = std::max(worst_steady, error);
    }
  }
  std::printf("noiseless, filtered frame: worst |p| %.2e m (ramp), %.2e m (steady), |v| %.2e m/s (ramp)\n", worst_ramp,
              worst_steady, worst_v_ramp);
  EXPECT_LT(worst_ramp, 1e-3);
  EXPECT_LT(worst_v_ramp, 1e-2);
  EXPECT_LT(worst_steady, 1e-4);
}

TEST(Estimator, PredictsForwardOverTheCommandDelay) {
  // The command applies 20 ms after it is computed; the output at t describes t + 20 ms,
  // predicted with the commands already sent, and matches the truth then. Past the newest
  // IMU sample f is held and beta is the frame filter's (lagging on the target's speed-up by
  // up to ~0.1 rad/s^2): 0.5 |dbeta| |p| (20 ms)^2 ~ 4e-5 m.
  FlightSetup setup = noiselessFlight("raw");
  setup.command_delay_s = 0.02;
  setup.forward_delay_s = 0.02;
  const std::vector<FlightSample> samples = fly(setup);
  double worst = 0.0, moved = 0.0;
  for (const FlightSample& s : samples) {
    if (s.t_s < 0.1) continue;
    EXPECT_NEAR(s.output.t_s, s.t_s + 0.02, 1e-12);
    worst = std::max(worst, (s.output.state.p_N_m - s.truth.p_N_m).norm());
    moved = std::max(moved, (s.truth.p_N_m - s.truth_now.p_N_m).norm());
  }
  std::printf("forward 20 ms: worst |p| %.2e m; the truth moves up to %.4f m in 20 ms\n", worst, moved);
  EXPECT_GT(moved, 0.01);  // predicting 20 ms ahead is not the same as the present
  EXPECT_LT(worst, 1e-4);
}

// ---- (b) noise -------------------------------------------------------------------------

class EstimatorUnderNoise : public ::testing::TestWithParam<double> {};

TEST_P(EstimatorUnderNoise, RmsErrorIsWellBelowTheRawMeasurements) {
  const double latency = GetParam();
  const std::vector<FlightSample> samples = fly(noisyFlight(latency));
  const testing::Errors e = errorsAfter(samples, 1.0);
  std::printf("latency %.3f s: RMS |p| raw %.4f m, estimated %.4f m; RMS |v| raw %.4f m/s, estimated %.4f m/s\n", latency,
              rms(e.raw_p), rms(e.estimate_p), rms(e.raw_v), rms(e.estimate_v));
  // White noise of 0.025 m per axis alone gives the raw measurement an RMS of 0.043 m.
  EXPECT_LT(rms(e.estimate_p), 0.6 * rms(e.raw_p));
  EXPECT_LT(rms(e.estimate_v), rms(e.raw_v));
  for (const FlightSample& s : samples) {
    if (s.t_s >= 0.2) {
      EXPECT_EQ(s.output.status, EstimatorStatus::kTracking) << s.t_s;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Latencies, EstimatorUnderNoise, ::testing::Values(0.0, 0.02, 0.05, 0.1));

TEST(Estimator, TimeCorrelatedNoiseStillEstimatedBetterThanRaw) {
  // Gauss-Markov noise (0.02 m, 0.3 s) looks like motion to any filter; the estimator still
  // removes the latency and the white part.
  FlightSetup setup = noisyFlight(0.05);
  setup.localisation.position_sigma_m = 0.01;
  setup.localisation.correlated_sigma_m = 0.02;
  const testing::Errors e = errorsAfter(fly(setup), 1.0);
  std::printf("correlated noise: RMS |p| raw %.4f m, estimated %.4f m\n", rms(e.raw_p), rms(e.estimate_p));
  EXPECT_LT(rms(e.estimate_p), 0.8 * rms(e.raw_p));
}

// ---- (c) outliers ------------------------------------------------------------------------

TEST(Estimator, OutliersAreRejectedCountedAndDoNotMoveTheEstimate) {
  const std::vector<double> outliers = {1.0, 1.5, 2.02, 2.5, 3.0, 3.5};
  FlightSetup clean = noisyFlight(0.05);
  FlightSetup dirty = clean;
  dirty.localisation.outlier_stamps_s = outliers;  // 2 m off in x
  const std::vector<FlightSample> a = fly(clean), b = fly(dirty);
  ASSERT_EQ(a.size(), b.size());
  const EstimatorCounts& ca = a.back().output.counts;
  const EstimatorCounts& cb = b.back().output.counts;
  // Same seed, same noise: the only difference is the six outliers, and each is rejected.
  EXPECT_EQ(cb.measurements_rejected - ca.measurements_rejected, 6);
  EXPECT_EQ(ca.measurements_accepted - cb.measurements_accepted, 6);
  EXPECT_EQ(cb.resets, 0);
  double worst_gap = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst_gap = std::max(worst_gap, (a[i].output.state.p_N_m - b[i].output.state.p_N_m).norm());
  // Without the outliers' good twins the estimate differs by what one 50 Hz sample is worth.
  EXPECT_LT(worst_gap, 0.01);
  std::printf("outliers: worst difference from the clean run %.4f m", worst_gap);

  // The check can fail: with the gate off, the outliers pull the estimate by many centimetres.
  FlightSetup ungated = dirty;
  ungated.estimator.gate_probability = 1.0;
  const std::vector<FlightSample> c = fly(ungated);
  double worst_ungated = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst_ungated = std::max(worst_ungated, (a[i].output.state.p_N_m - c[i].output.state.p_N_m).norm());
  std::printf(", with the gate off %.4f m\n", worst_ungated);
  EXPECT_GT(worst_ungated, 0.05);
}

TEST(Estimator, APersistentJumpReanchorsAfterTheConfiguredRejections) {
  // The localisation re-anchors 1 m off at 2 s and stays there: the gate rejects the first
  // reset_after_rejections measurements, then the filter restarts at the new frame, and says so.
  FlightSetup setup = noisyFlight(0.05);
  for (int k = 100; k < 250; ++k) setup.localisation.outlier_stamps_s.push_back(0.02 * k);
  setup.localisation.outlier_offset_N_m = {0.0, 1.0, 0.0};
  const std::vector<FlightSample> samples = fly(setup);
  const EstimatorCounts& counts = samples.back().output.counts;
  EXPECT_EQ(counts.resets, 1);
  EXPECT_EQ(counts.last_reset, ResetReason::kRejectionStreak);
  EXPECT_EQ(counts.measurements_rejected, setup.estimator.reset_after_rejections);
  EXPECT_NEAR(counts.last_reset_s, 2.0 + 0.02 * (setup.estimator.reset_after_rejections - 1), 1e-9);
  for (const FlightSample& s : samples) {
    if (s.t_s > 3.0) {
      EXPECT_LT((s.output.state.p_N_m - s.truth.p_N_m - Eigen::Vector3d(0.0, 1.0, 0.0)).norm(), 0.08) << s.t_s;
    }
  }
}

// ---- (d) dropout -------------------------------------------------------------------------

TEST(Estimator, RidesOutADropoutAndRecovers) {
  FlightSetup setup = noisyFlight(0.05);
  setup.localisation.dropout_from_s = 2.0;
  setup.localisation.dropout_to_s = 2.5;
  const std::vector<FlightSample> samples = fly(setup);
  std::vector<double> before, during, after;
  double previous_sigma = 0.0;
  int predicting = 0, sigma_grew = 0, sigma_steps = 0;
  for (const FlightSample& s : samples) {
    const double error = (s.output.state.p_N_m - s.truth.p_N_m).norm();
    const double sigma = std::sqrt(s.output.covariance_diagonal.head<3>().sum());
    if (s.t_s < 0.1) continue;  // the first measurement arrives at 0.05 s
    ASSERT_TRUE(s.output.valid()) << s.t_s;
    if (s.t_s >= 1.0 && s.t_s < 2.0) before.push_back(error);
    // The last measurement before the gap (stamped 1.98 s) arrives at 2.03 s.
    if (s.t_s >= 2.04 && s.t_s < 2.55) {
      during.push_back(error);
      EXPECT_LT(error, 3.0 * sigma + 0.01) << s.t_s;  // the covariance knows how wrong it may be
      sigma_grew += sigma > previous_sigma;
      ++sigma_steps;
      predicting += s.output.status == EstimatorStatus::kPredicting;
    }
    if (s.t_s >= 2.85) after.push_back(error);
    previous_sigma = sigma;
  }
  std::printf("dropout: RMS |p| before %.4f m, worst during %.4f m, RMS after %.4f m\n", rms(before), maxOf(during), rms(after));
  EXPECT_EQ(sigma_grew, sigma_steps);  // prediction only: the covariance grows at every step
  EXPECT_GT(predicting, 20);           // and says so, past the 0.2 s timeout
  EXPECT_LT(maxOf(during), 0.15);
  EXPECT_GT(maxOf(during), 2.0 * rms(before));  // it did drift: the dropout was real
  EXPECT_LT(rms(after), 1.5 * rms(before));
  EXPECT_EQ(samples.back().output.status, EstimatorStatus::kTracking);
}

// ---- (e) bad input and divergence ---------------------------------------------------------

TEST(Estimator, NonFiniteAndImpossibleInputsAreIgnoredCountedAndChangeNothing) {
  // Every step also gets NaN, Inf and out-of-range IMU samples, measurements, commands and
  // times: the outputs stay bit for bit those of the clean run.
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  FlightSetup clean = noisyFlight(0.05);
  clean.duration_s = 2.0;
  FlightSetup dirty = clean;
  dirty.each_step = [&](double t, RelativeStateEstimator& estimator) {
    mpc::FrameMotion imu;
    imu.specific_force_N_mps2.x() = 1e7;  // finite, but no IMU reads 1e6 g
    estimator.addImu(t + 0.002, imu);
    imu.rate_N_radps.y() = nan;
    estimator.addImu(t + 0.001, imu);
    estimator.addImu(nan, mpc::FrameMotion{});
    mpc::RelativeState m;
    m.p_N_m.x() = inf;
    estimator.addMeasurement(t - 0.05, m, true);
    m.p_N_m.x() = 0.0;
    m.q_NB.coeffs().setConstant(nan);
    estimator.addMeasurement(t - 0.05, m, false);
    estimator.addMeasurement(nan, mpc::RelativeState{}, true);
    mpc::Command command;
    command.rate_B_radps.z() = -inf;
    estimator.addCommand(t + 0.003, command);
    estimator.addCommand(nan, mpc::Command{});
    const EstimatorOutput out = estimator.estimate(nan);
    EXPECT_TRUE(out.state.toVector().allFinite());
  };
  const std::vector<FlightSample> a = fly(clean), b = fly(dirty);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].output.state.toVector(), b[i].output.state.toVector()) << a[i].t_s;
    EXPECT_EQ(a[i].output.covariance_diagonal, b[i].output.covariance_diagonal) << a[i].t_s;
  }
  EXPECT_EQ(a.back().output.counts.invalid_inputs, 0);
  EXPECT_EQ(b.back().output.counts.invalid_inputs, 9L * static_cast<long>(b.size()));
}

TEST(Estimator, ADivergedFilterResetsToTheNextMeasurementAndSaysSo) {
  // For 75 ms the target IMU reads 150 m/s^2 too much in x (within its 16 g range, so not
  // refused): the prediction passes max_speed_mps (10 here) after 67 ms, the filter resets
  // (never emitting a non-finite value) and restarts at the next measurement, stamped after.
  FlightSetup setup = noisyFlight(0.05);
  setup.duration_s = 3.0;
  setup.estimator.max_speed_mps = 10.0;
  setup.tamper_imu = [](double t, mpc::FrameMotion& imu) {
    if (t >= 1.5 - 1e-9 && t < 1.575 - 1e-9) imu.specific_force_N_mps2.x() += 150.0;
  };
  const std::vector<FlightSample> samples = fly(setup);
  bool saw_uninitialised = false;
  for (const FlightSample& s : samples) {
    const EstimatorOutput& out = s.output;
    ASSERT_TRUE(out.state.toVector().allFinite() && out.frame.specific_force_N_mps2.allFinite() &&
                out.frame.rate_N_radps.allFinite() && out.covariance_diagonal.allFinite())
        << s.t_s;
    if (s.t_s > 1.5 && s.t_s < 1.65) saw_uninitialised |= !out.valid();
    if (s.t_s > 2.0) {
      EXPECT_TRUE(out.valid()) << s.t_s;
      EXPECT_LT((out.state.p_N_m - s.truth.p_N_m).norm(), 0.05) << s.t_s;
    }
  }
  EXPECT_TRUE(saw_uninitialised);
  const EstimatorCounts& counts = samples.back().output.counts;
  EXPECT_EQ(counts.resets, 1);
  EXPECT_EQ(counts.last_reset, ResetReason::kDiverged);
  EXPECT_NEAR(counts.last_reset_s, 1.57, 0.0051);
}

// ---- (g) determinism ----------------------------------------------------------------------

TEST(Estimator, SameInputsGiveTheSameOutputsBitForBit) {
  FlightSetup setup = noisyFlight(0.05);
  setup.duration_s = 2.0;
  const std::vector<FlightSample> a = fly(setup), b = fly(setup);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].output.state.toVector(), b[i].output.state.toVector());
    EXPECT_EQ(a[i].output.covariance_diagonal, b[i].output.covariance_diagonal);
    EXPECT_EQ(a[i].output.frame.angular_accel_N_radps2, b[i].output.frame.angular_accel_N_radps2);
  }
  setup.seed = 2;  // and the noise does matter
  const std::vector<FlightSample> c = fly(setup);
  EXPECT_NE(a.back().output.state.toVector(), c.back().output.state.toVector());
}

// ---- roll-back, commands, bias ------------------------------------------------------------

// A target spinning in place and a hovering quadrotor, integrated by the relative model
// itself: the measurements' truth for the roll-back tests.
struct SpinScenario {
  mpc::FrameMotion imu;
  std::vector<mpc::RelativeState> truth;  // every 5 ms
  SpinScenario() {
    imu.rate_N_radps = {0.0, 0.1, 0.4};
    mpc::RelativeState x;
    x.p_N_m = {-1.0, 0.3, 2.0};
    x.v_N_mps = {0.2, -0.1, 0.05};
    mpc::StateVector state = x.toVector();
    for (int i = 0; i <= 600; ++i) {
      truth.push_back(mpc::RelativeState::fromVector(state));
      state = mpc::discreteStep(state, mpc::Command{}.toVector(), imu, 0.005, 1);
    }
  }
};

TEST(Estimator, OutOfOrderMeasurementsGiveTheSameStateAsInOrder) {
  // Roll-back and re-propagation fuse every measurement at its stamp whatever the arrival
  // order: after all have arrived the two estimators agree to round-off.
  const SpinScenario scenario;
  RandomStream noise(3), shuffle(4);
  std::vector<std::pair<double, mpc::RelativeState>> measurements;
  for (int i = 0; i <= 600; i += 4) {
    mpc::RelativeState m = scenario.truth[i];
    m.p_N_m += noise.gaussian3(0.02);
    measurements.emplace_back(0.005 * i, m);
  }
  EstimatorConfig config;
  config.gate_probability = 1.0;  // the gate decides at first sight: the two orders must not differ there
  RelativeStateEstimator in_order(config), shuffled(config);
  std::size_t next = 0;
  std::vector<std::pair<double, mpc::RelativeState>> waiting;
  for (int i = 0; i <= 600; ++i) {
    const double t = 0.005 * i;
    in_order.addImu(t, scenario.imu);
    shuffled.addImu(t, scenario.imu);
    // Each measurement arrives 40 ms late; the shuffled one's in blocks of three, reversed.
    while (next < measurements.size() && measurements[next].first <= t - 0.04 + 1e-9) {
      in_order.addMeasurement(measurements[next].first, measurements[next].second, false);
      waiting.push_back(measurements[next]);
      ++next;
    }
    if (waiting.size() == 3 || (i == 600 && !waiting.empty())) {
      for (auto it = waiting.rbegin(); it != waiting.rend(); ++it) shuffled.addMeasurement(it->first, it->second, false);
      waiting.clear();
    }
  }
  const EstimatorOutput a = in_order.estimate(3.0), b = shuffled.estimate(3.0);
  EXPECT_LT((a.state.toVector() - b.state.toVector()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.covariance_diagonal - b.covariance_diagonal).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(a.counts.measurements_accepted, b.counts.measurements_accepted);
}

TEST(Estimator, ACommandToldLateIsReappliedFromItsTime) {
  // A command whose apply time the IMU has already passed re-propagates the history: the
  // result equals the estimator that knew it in time. Measurements stop at 0.4 s, so that
  // the command's effect is not measured away.
  const SpinScenario scenario;
  RelativeStateEstimator early{EstimatorConfig{}}, late{EstimatorConfig{}}, never{EstimatorConfig{}};
  mpc::Command climb;
  climb.thrust_mps2 = 11.0;
  climb.rate_B_radps = {0.2, 0.0, 0.1};
  early.addCommand(0.5, climb);
  for (int i = 0; i <= 140; ++i) {
    const double t = 0.005 * i;
    for (RelativeStateEstimator* e : {&early, &late, &never}) {
      e->addImu(t, scenario.imu);
      if (i % 4 == 0 && t <= 0.4) e->addMeasurement(t, scenario.truth[i], true);
    }
    if (i == 120) late.addCommand(0.5, climb);  // told 0.1 s after it applied
  }
  const EstimatorOutput a = early.estimate(0.7), b = late.estimate(0.7), c = never.estimate(0.7);
  EXPECT_LT((a.state.toVector() - b.state.toVector()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.covariance_diagonal - b.covariance_diagonal).cwiseAbs().maxCoeff(), 1e-15);
  // and the command does matter: 1.2 m/s^2 more thrust for 0.2 s is 2.4 cm
  EXPECT_NEAR((c.state.p_N_m - a.state.p_N_m).norm(), 0.024, 0.004);
}

TEST(Estimator, BiasStateAbsorbsAnImuBiasAndAThrustScaleError) {
  // The target IMU reads f + (0.15, -0.1, 0.2) m/s^2 and the quadrotor makes 4 % more thrust
  // than the estimator is told: v_dot's model is off by b = b_imu + 0.04 T_told R e3. The
  // bias state converges to it, and the estimate is better than without the state.
  const Eigen::Vector3d imu_bias(0.15, -0.1, 0.2);
  FlightSetup setup = noisyFlight(0.05);
  setup.simulator.quadrotor.mode = "ideal";
  setup.duration_s = 8.0;
  setup.tamper_imu = [&](double, mpc::FrameMotion& imu) { imu.specific_force_N_mps2 += imu_bias; };
  setup.tamper_command = [](double, mpc::Command& command) { command.thrust_mps2 /= 1.04; };
  FlightSetup without = setup;
  without.estimator.estimate_bias = false;
  const std::vector<FlightSample> with_bias = fly(setup), no_bias = fly(without);
  Eigen::Vector3d estimated = Eigen::Vector3d::Zero(), expected = Eigen::Vector3d::Zero();
  int n = 0;
  for (const FlightSample& s : with_bias) {
    if (s.t_s < 6.0) continue;
    estimated += s.output.specific_force_bias_N_mps2;
    expected += imu_bias + 0.04 * s.told.thrust_mps2 * (s.truth_now.q_NB * Eigen::Vector3d::UnitZ());
    ++n;
  }
  estimated /= n;
  expected /= n;
  std::printf("bias over the last 2 s: estimated (%.3f, %.3f, %.3f), expected (%.3f, %.3f, %.3f) m/s^2\n", estimated.x(),
              estimated.y(), estimated.z(), expected.x(), expected.y(), expected.z());
  // Of 0.6 m/s^2 the state misses ~0.05: the thrust-scale part turns with the thrust as the
  // driver accelerates (+-0.03 m/s^2), which a random walk in N follows late.
  EXPECT_LT((estimated - expected).norm(), 0.08);
  const testing::Errors e_with = errorsAfter(with_bias, 3.0), e_without = errorsAfter(no_bias, 3.0);
  std::printf("bias: RMS |p| with the state %.4f m, without %.4f m; |v| %.4f m/s, without %.4f m/s\n", rms(e_with.estimate_p),
              rms(e_without.estimate_p), rms(e_with.estimate_v), rms(e_without.estimate_v));
  EXPECT_LT(rms(e_with.estimate_p), rms(e_without.estimate_p));
  EXPECT_LT(rms(e_with.estimate_v), 0.7 * rms(e_without.estimate_v));
}

TEST(Estimator, WorldBiasStateTakesUpTheDragOfAWindConstantInW) {
  // Isotropic rotor drag k = 0.5 1/s (a = -k (v_W - wind_W), no body drag) in a steady wind
  // (1.5, 1, 0) m/s, nothing else off: the model's missing acceleration is k wind_W, fixed in W
  // (0.90 m/s^2, turning in N at the target's 0.5 rad/s), plus -k v_W, which moves with the
  // flight. The W-fixed state follows k R_NW wind_W; without it the slow random walk in N
  // cannot follow the turning part and the velocity estimate is worse.
  const double k = 0.5;
  const Eigen::Vector3d wind_W(1.5, 1.0, 0.0);
  FlightSetup setup = noisyFlight(0.05);
  setup.simulator.quadrotor.mode = "ideal";
  setup.simulator.vehicle.drag.rotor_drag_B_per_s = Eigen::Vector3d::Constant(k);
  setup.simulator.vehicle.drag.body_drag_per_m = 0.0;
  setup.simulator.wind.mean_W_mps = wind_W;
  setup.duration_s = 12.0;
  setup.estimator.initial_bias_sigma_mps2 = 1.0;  // the measured walk in N (0.05): the turning part must go to b_W
  FlightSetup without = setup;
  setup.estimator.estimate_world_bias = true;
  const std::vector<FlightSample> with_state = fly(setup), no_state = fly(without);
  double worst = 0.0, sum = 0.0;
  int n = 0;
  for (const FlightSample& s : with_state) {
    if (s.t_s < 8.0) continue;  // 3 rad of turn after the 2 s ramp
    const Eigen::Vector3d expected = s.q_WN.conjugate() * (k * wind_W);
    const double error = (s.output.world_bias_N_mps2 - expected).norm();
    worst = std::max(worst, error);
    sum += error;
    ++n;
  }
  const testing::Errors e_with = errorsAfter(with_state, 4.0), e_without = errorsAfter(no_state, 4.0);
  const double mean = sum / n;
  std::printf("world bias: |b_W - k R_NW wind| over the last 4 s mean %.3f, worst %.3f m/s^2 (of %.3f); RMS |v| with %.4f, without %.4f m/s\n",
              mean, worst, (k * wind_W).norm(), rms(e_with.estimate_v), rms(e_without.estimate_v));
  // It follows the turning vector (a state held at its start would be off by up to 2 x 0.9 as
  // it turns): what it misses is the -k v_W of the flight itself (+-0.25 m/s^2), which it
  // shares with b.
  EXPECT_LT(mean, 0.25);
  EXPECT_LT(worst, 0.45);
  EXPECT_LT(rms(e_with.estimate_v), 0.8 * rms(e_without.estimate_v));
}

TEST(Estimator, ModelledRotorDragLeavesTheBiasOnlyTheTargetsOwnMotion) {
  // Isotropic rotor drag k = 0.5 1/s, no wind, the target driving its circle at 1 m/s: the
  // air velocity is the target's own (constant in N: (1, 0, 0) after the 2 s ramp) plus the
  // quadrotor's through air at rest in W, v + Omega x p, which its Lissajous keeps changing.
  // With that part modelled (rotor_drag_B_per_s = k), the bias holds only -k v_target_N,
  // a constant; without it, it must follow the changing part too, and the estimate is worse.
  const double k = 0.5;
  FlightSetup setup = noisyFlight(0.05);
  setup.simulator.quadrotor.mode = "ideal";
  setup.simulator.vehicle.drag.rotor_drag_B_per_s = Eigen::Vector3d::Constant(k);
  setup.simulator.vehicle.drag.body_drag_per_m = 0.0;
  setup.duration_s = 10.0;
  setup.estimator.initial_bias_sigma_mps2 = 1.0;
  FlightSetup without = setup;
  setup.rotor_drag_B_per_s = Eigen::Vector3d::Constant(k);
  const std::vector<FlightSample> with_model = fly(setup), no_model = fly(without);
  const Eigen::Vector3d expected(-k * setup.simulator.motion.speed_mps, 0.0, 0.0);
  auto biasError = [&](const std::vector<FlightSample>& samples, double& mean, double& worst) {
    double sum = 0.0;
    int n = 0;
    worst = 0.0;
    for (const FlightSample& s : samples) {
      if (s.t_s < 5.0) continue;  // 3 s after the ramp: the bias has settled
      const double error = (s.output.specific_force_bias_N_mps2 - expected).norm();
      worst = std::max(worst, error);
      sum += error;
      ++n;
    }
    mean = sum / n;
  };
  double mean_with = 0.0, worst_with = 0.0, mean_without = 0.0, worst_without = 0.0;
  biasError(with_model, mean_with, worst_with);
  biasError(no_model, mean_without, worst_without);
  const testing::Errors e_with = errorsAfter(with_model, 5.0), e_without = errorsAfter(no_model, 5.0);
  std::printf("rotor drag: |b + k v_target| after 5 s mean %.3f worst %.3f m/s^2 modelled, %.3f / %.3f not; RMS |v| %.4f / %.4f m/s\n",
              mean_with, worst_with, mean_without, worst_without, rms(e_with.estimate_v), rms(e_without.estimate_v));
  // Modelled, what is left is the estimate's noise through the bias's walk; not modelled, the
  // bias carries k |v + Omega x p| (0.5 x 0.5 to 1.2 m/s: 0.25 to 0.6 m/s^2).
  EXPECT_LT(mean_with, 0.1);
  EXPECT_LT(mean_with, 0.5 * mean_without);
  EXPECT_LT(rms(e_with.estimate_v), rms(e_without.estimate_v));
}

TEST(Estimator, AVelocityGivenAsTheWorldDifferenceStartsOffByOmegaCrossPAndIsRejected) {
  // v is dp/dt in N. Given instead as R_NW (tdot_B - tdot_N) = v + Omega x p, the mistake a
  // hand-fed default preset made (its estimate jumped by -1.4 m/s at the first fused
  // measurement), a single measurement looks plausible: the filter starts Omega x p off,
  // 1.42 m/s at p = (-2, 0, 2) on a target yawing at 0.71 rad/s, and then rejects what
  // follows. Given as dp/dt, it starts on the truth and rejects nothing. The truth is the
  // relative model itself (hover thrust over a target turning in place), measured without
  // noise 50 ms late at 100 Hz, IMU at 200 Hz.
  mpc::FrameMotion frame;
  frame.specific_force_N_mps2 = {0.0, 0.0, kGravity_mps2};
  frame.rate_N_radps = {0.0, 0.0, 0.71};
  const mpc::Command hover;
  for (const bool world_difference : {false, true}) {
    RelativeStateEstimator estimator(EstimatorConfig{});
    mpc::RelativeState start;
    start.p_N_m = {-2.0, 0.0, 2.0};
    std::vector<mpc::StateVector> truth{start.toVector()};
    double first_error_mps = -1.0;
    for (int k = 0; k <= 400; ++k) {  // 2 s of 5 ms
      const double t = 0.005 * k;
      estimator.addImu(t, frame);
      estimator.addCommand(t, hover);
      if (k % 2 == 0 && k >= 10) {
        mpc::RelativeState measured = mpc::RelativeState::fromVector(truth[k - 10]);
        if (world_difference) measured.v_N_mps += frame.rate_N_radps.cross(measured.p_N_m);
        estimator.addMeasurement(0.005 * (k - 10), measured, true);
        if (first_error_mps < 0.0)
          first_error_mps = (estimator.estimate(t).state.v_N_mps - truth[k].segment<3>(3)).norm();
      }
      truth.push_back(mpc::discreteStep(truth.back(), hover.toVector(), frame, 0.005, 1));
    }
    const EstimatorCounts& counts = estimator.counts();
    SCOPED_TRACE(world_difference ? "v + Omega x p" : "dp/dt");
    std::printf("velocity as %s: first fused |v - v_true| %.3g m/s, %ld rejected, %ld resets in 2 s\n",
                world_difference ? "v + Omega x p" : "dp/dt", first_error_mps, counts.measurements_rejected, counts.resets);
    if (world_difference) {
      EXPECT_NEAR(first_error_mps, 2.0 * 0.71, 0.05);  // |Omega x p|, moved little over 50 ms
      EXPECT_GT(counts.measurements_rejected, 10);
    } else {
      EXPECT_LT(first_error_mps, 1e-6);  // the same model: round-off over 50 ms of prediction
      EXPECT_EQ(counts.measurements_rejected, 0);
      EXPECT_EQ(counts.resets, 0);
    }
  }
}

}  // namespace
}  // namespace coni::estimation
