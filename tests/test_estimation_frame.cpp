// beta from the target's gyro stream (the frame filter): against a known sinusoidal Omega and
// its exact derivative, within the documented lag; against the closed-form frequency
// response of its steady-state gains; on a ramp; under noise; and from the simulator's deck.
#include <gtest/gtest.h>

#include <complex>
#include <cstdio>
#include <numbers>

#include "coni/common/random.hpp"
#include "coni/estimation/frame_filter.hpp"
#include "estimation_harness.hpp"

namespace coni::estimation {
namespace {

constexpr double kPeriod_s = 0.005;  // 200 Hz

struct Sinusoid {
  Eigen::Vector3d amplitude{0.3, 0.2, 0.25}, phase{0.0, 1.0, 2.0};
  double omega = 1.0;
  Eigen::Vector3d rate(double t) const {
    return {amplitude.x() * std::sin(omega * t + phase.x()), amplitude.y() * std::sin(omega * t + phase.y()),
            amplitude.z() * std::sin(omega * t + phase.z())};
  }
  Eigen::Vector3d beta(double t) const {
    return {amplitude.x() * omega * std::cos(omega * t + phase.x()), amplitude.y() * omega * std::cos(omega * t + phase.y()),
            amplitude.z() * omega * std::cos(omega * t + phase.z())};
  }
};

TEST(FrameFilter, BetaOfASinusoidIsItsExactDerivativeDelayedByTheDocumentedLag) {
  // At 1 rad/s the default filter's lag (0.247 s at 200 Hz, docs/estimator.md) is a phase of
  // 0.25 rad: undelayed, the estimate is ~25 % of the amplitude off; delayed by the lag, the
  // rest is the second-order amplitude droop, under 3 %.
  const FrameFilterConfig config;
  FrameMotionFilter filter(config);
  const double lag = filter.betaLag_s(kPeriod_s);
  EXPECT_NEAR(lag, 0.247, 0.002);
  const Sinusoid signal;
  double delayed = 0.0, undelayed = 0.0, omega_error = 0.0;
  for (int k = 0; k <= 2400; ++k) {
    const double t = k * kPeriod_s;
    mpc::FrameMotion sample;
    sample.rate_N_radps = signal.rate(t);
    filter.add(t, sample);
    if (t < 4.0) continue;  // the filter's start-up has decayed
    const mpc::FrameMotion out = filter.at(t);
    const Eigen::Vector3d scale = signal.amplitude * signal.omega;
    delayed = std::max(delayed, ((out.angular_accel_N_radps2 - signal.beta(t - lag)).cwiseQuotient(scale)).cwiseAbs().maxCoeff());
    undelayed = std::max(undelayed, ((out.angular_accel_N_radps2 - signal.beta(t)).cwiseQuotient(scale)).cwiseAbs().maxCoeff());
    omega_error = std::max(omega_error, ((out.rate_N_radps - signal.rate(t)).cwiseQuotient(scale)).cwiseAbs().maxCoeff());
  }
  std::printf("beta at 1 rad/s: lag %.4f s; error delayed %.4f, undelayed %.4f of the amplitude; Omega %.4f s x amplitude\n", lag,
              delayed, undelayed, omega_error);
  EXPECT_LT(delayed, 0.03);
  EXPECT_GT(undelayed, 0.2);
  // Omega itself has no first-order lag: its error is the curvature term (1 - a) h^2 / b
  // Omega_ddot, an eighth of what a lag of `lag` would give.
  const Eigen::Vector2d g = SlopeFilter(config.gyro_sigma_radps, config.beta_rate_noise_radps3_rthz).steadyGains(kPeriod_s);
  const double curvature_s2 = (1.0 - g(0)) * kPeriod_s * kPeriod_s / g(1);
  EXPECT_NEAR(omega_error, curvature_s2 * signal.omega, 0.1 * curvature_s2 * signal.omega);
  EXPECT_LT(omega_error, 0.2 * lag * signal.omega);
}

TEST(FrameFilter, RunningFilterMatchesTheClosedFormResponseOfItsSteadyGains) {
  // beta = (b / h) z (z - 1) / (z^2 - (2 - a - b) z + 1 - a) Omega: once the gains have
  // converged, the running filter's beta is that transfer function applied to the sinusoid.
  const FrameFilterConfig config;
  FrameMotionFilter filter(config);
  const SlopeFilter gains_source(config.gyro_sigma_radps, config.beta_rate_noise_radps3_rthz);
  const Eigen::Vector2d g = gains_source.steadyGains(kPeriod_s);
  const double a = g(0), b = g(1);
  for (double omega : {0.3, 1.0, 3.0}) {
    FrameMotionFilter run(config);
    const std::complex<double> z = std::polar(1.0, omega * kPeriod_s);
    const std::complex<double> H = (b / kPeriod_s) * z * (z - 1.0) / (z * z - (2.0 - a - b) * z + (1.0 - a));
    double worst = 0.0;
    for (int k = 0; k <= 4000; ++k) {
      const double t = k * kPeriod_s;
      mpc::FrameMotion sample;
      sample.rate_N_radps.x() = std::sin(omega * t);
      run.add(t, sample);
      if (t < 15.0) continue;
      const double expected = (H * std::exp(std::complex<double>(0.0, omega * t - std::numbers::pi / 2))).real();
      worst = std::max(worst, std::abs(run.at(t).angular_accel_N_radps2.x() - expected));
    }
    EXPECT_LT(worst, 1e-6 * omega) << omega;
    // and at low frequency the phase is the documented lag's
    if (omega == 0.3) {
      EXPECT_NEAR(-std::arg(H / std::complex<double>(0.0, omega)) / omega, gains_source.slopeLag_s(kPeriod_s), 2e-3);
    }
  }
}

TEST(FrameFilter, FollowsARampWithoutLag) {
  // Omega = Omega0 + c t: the constant-slope model is exact, so Omega and beta converge to it.
  FrameMotionFilter filter{FrameFilterConfig{}};
  const Eigen::Vector3d omega0(0.1, -0.2, 0.3), c(0.05, 0.2, -0.4);
  for (int k = 0; k <= 2000; ++k) {
    mpc::FrameMotion sample;
    sample.rate_N_radps = omega0 + c * (k * kPeriod_s);
    filter.add(k * kPeriod_s, sample);
  }
  const mpc::FrameMotion out = filter.at(10.0);
  EXPECT_LT((out.rate_N_radps - (omega0 + 10.0 * c)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((out.angular_accel_N_radps2 - c).cwiseAbs().maxCoeff(), 1e-9);
  // at() carries Omega forward by the horizon assumption
  EXPECT_LT((filter.at(10.5).rate_N_radps - (omega0 + 10.5 * c)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(FrameFilter, BetaNoiseUnderThePapersGyroNoiseIsAsDocumented) {
  // The paper's 0.044 rad/s per sample at 200 Hz: the steady filter passes sigma sqrt(sum h_k^2)
  // of it to beta, 0.025 rad/s^2 (docs/estimator.md), against 12 rad/s^2 for a raw difference.
  const FrameFilterConfig config;
  FrameMotionFilter filter(config);
  RandomStream noise(17);
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (int k = 0; k <= 24000; ++k) {
    mpc::FrameMotion sample;
    sample.rate_N_radps = Eigen::Vector3d(0.0, 0.0, 0.5) + noise.gaussian3(config.gyro_sigma_radps);
    filter.add(k * kPeriod_s, sample);
    if (k < 2000) continue;
    const double beta = filter.at(k * kPeriod_s).angular_accel_N_radps2.z();
    sum += beta;
    sum2 += beta * beta;
    ++n;
  }
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  std::printf("beta noise: %.4f rad/s^2\n", sd);
  // 110 s of samples with a correlation time of ~0.2 s: the sample sd is good to ~5 %.
  EXPECT_NEAR(sd, 0.025, 0.004);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
}

TEST(FrameFilter, EstimatorOutputsTheDecksBetaWithinTheLag) {
  // The rolling, pitching deck on its circle, exact IMU: the estimator's output beta against
  // the motion's exact beta at the sample time minus the lag; beta = 0 (the paper) is off by
  // all of it.
  testing::FlightSetup setup;
  setup.simulator = testing::circlingTarget("ideal");
  setup.simulator.motion.type = "deck";
  setup.simulator.imu.accel_noise_mps2 = setup.simulator.imu.gyro_noise_radps = 0.0;
  setup.duration_s = 8.0;
  const std::vector<testing::FlightSample> samples = testing::fly(setup);
  const FrameMotionFilter probe{FrameFilterConfig{}};
  const double lag = probe.betaLag_s(kPeriod_s);
  sim::TargetMotion motion(setup.simulator.motion, deriveSeed(setup.simulator.seed, sim::seed_streams::kTargetMotion));
  double worst = 0.0, largest = 0.0;
  for (const testing::FlightSample& s : samples) {
    if (s.t_s < 3.0) continue;
    const Eigen::Vector3d exact_now = motion.at(s.t_s).angular_accel_N_radps2;
    const Eigen::Vector3d exact_lagged = motion.at(s.t_s - lag).angular_accel_N_radps2;
    worst = std::max(worst, (s.output.frame.angular_accel_N_radps2 - exact_lagged).norm());
    largest = std::max(largest, exact_now.norm());
  }
  std::printf("deck beta: largest %.4f rad/s^2, worst error against the lagged truth %.5f\n", largest, worst);
  EXPECT_GT(largest, 0.05);
  EXPECT_LT(worst, 0.05 * largest);
}

}  // namespace
}  // namespace coni::estimation
