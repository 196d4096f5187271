// Sensor models: the noise has the configured spread and no bias, the moving average delays
// and smooths as a moving average must, latency delays, and seeds make runs repeatable.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coni/common/rotation.hpp"
#include "coni/sim/relative_estimate.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/sim/target_imu.hpp"

namespace coni::sim {
namespace {

constexpr int kSamples = 100000;

// Per-axis sample mean and standard deviation of a stream of 3-vectors.
struct Moments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_squares = Eigen::Vector3d::Zero();
  int n = 0;
  void add(const Eigen::Vector3d& x) {
    sum += x;
    sum_squares += x.cwiseProduct(x);
    ++n;
  }
  Eigen::Vector3d mean() const { return sum / n; }
  Eigen::Vector3d sigma() const { return (sum_squares / n - mean().cwiseProduct(mean())).cwiseSqrt(); }
};

// With 1e5 samples the standard error of a sample sigma is sigma / sqrt(2e5) = 0.22 %, and
// of a mean sigma / sqrt(1e5) = 0.32 % of sigma: 5 % and 2 % bounds are over six standard
// errors, and the seeds are fixed, so these checks are exact and can only fail on a real bias.
void expectGaussian(const Moments& m, double sigma, const char* what) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.sigma()(i), sigma, 0.05 * sigma) << what << " axis " << i;
    EXPECT_NEAR(m.mean()(i), 0.0, 0.02 * sigma) << what << " axis " << i;
  }
}

TEST(RelativeEstimate, NoiseHasThePapersSigmasAndZeroMean) {
  const LocalisationConfig config;  // the paper's: 0.025 m, 0.025 m/s, 0.044 rad
  SimulatedLocalisation estimator(config, 42);
  mpc::RelativeState truth;
  truth.p_N_m = {-1.0, 0.5, 2.0};
  truth.v_N_mps = {0.2, 0.0, -0.1};
  truth.q_NB = quaternionFromRotationVector({0.1, 0.2, -0.3});
  Moments position, velocity, attitude;
  for (int k = 0; k < kSamples; ++k) {
    const mpc::RelativeState e = estimator.estimate(0.01 * k, truth);
    position.add(e.p_N_m - truth.p_N_m);
    velocity.add(e.v_N_mps - truth.v_N_mps);
    attitude.add(rotationVectorFromQuaternion(truth.q_NB.conjugate() * e.q_NB));
  }
  expectGaussian(position, config.position_m, "position");
  expectGaussian(velocity, config.velocity_mps, "velocity");
  expectGaussian(attitude, config.attitude_rad, "attitude");
}

TEST(TargetImu, NoiseHasTheConfiguredSigmasAndZeroMean) {
  ImuConfig config;
  config.filter_window = 1;
  TargetImu imu(config, 7);
  TargetState truth;
  truth.q_WN = quaternionFromRotationVector({0.0, 0.0, 1.0});
  truth.rate_N_radps = {0.0, 0.0, 0.5};
  const mpc::FrameMotion exact = truth.exactImu();
  Moments accel, gyro;
  for (int k = 0; k < kSamples; ++k) {
    imu.sample(truth);
    accel.add(imu.raw().specific_force_N_mps2 - exact.specific_force_N_mps2);
    gyro.add(imu.raw().rate_N_radps - exact.rate_N_radps);
  }
  expectGaussian(accel, config.accel_noise_mps2, "accelerometer");
  expectGaussian(gyro, config.gyro_noise_radps, "gyro");
}

TEST(MovingAverage, DelaysARampByHalfTheWindow) {
  // The mean of the last n samples of t_k = k lags the newest by (n - 1) / 2 samples.
  const int n = 8;
  MovingAverage filter(n);
  Eigen::Vector3d average;
  for (int k = 0; k < 100; ++k) average = filter.push(Eigen::Vector3d::Constant(k));
  EXPECT_NEAR(average.x(), 99.0 - (n - 1) / 2.0, 1e-12);
}

TEST(MovingAverage, AttenuatesASinusoidByTheDirichletKernel) {
  // Gain of an n-sample moving average at frequency f (cycles per sample): |sin(pi f n) / (n sin(pi f))|.
  const int n = 10;
  const double f = 0.03;
  MovingAverage filter(n);
  double peak = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double y = filter.push(Eigen::Vector3d::Constant(std::sin(2 * std::numbers::pi * f * k))).x();
    if (k > 200) peak = std::max(peak, std::abs(y));
  }
  const double gain = std::abs(std::sin(std::numbers::pi * f * n) / (n * std::sin(std::numbers::pi * f)));
  EXPECT_NEAR(peak, gain, 2e-3);  // the sampled peak misses the true one by under 1 - cos(pi f) = 0.4 %
  EXPECT_LT(gain, 0.9);           // and it does smooth
}

TEST(MovingAverage, DividesTheVarianceOfWhiteNoiseByTheWindow) {
  const int n = 16;
  ImuConfig config;
  config.filter_window = n;
  TargetImu imu(config, 8);
  const TargetState truth;
  Moments filtered;
  for (int k = 0; k < kSamples; ++k) {
    imu.sample(truth);
    // Every n-th output: those windows do not overlap, so the samples are independent.
    if (k % n == n - 1) filtered.add(imu.filtered().rate_N_radps - truth.rate_N_radps);
  }
  // kSamples / n = 6250 samples: the sigma's standard error is 0.9 %; 5 % is over five of them.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(filtered.sigma()(i), config.gyro_noise_radps / std::sqrt(n), 0.05 * config.gyro_noise_radps / std::sqrt(n));
}

TEST(TargetImu, BetaEstimateFollowsAConstantAngularAcceleration) {
  ImuConfig config;
  config.gyro_noise_radps = 0.0;
  config.accel_noise_mps2 = 0.0;
  config.estimate_beta = true;
  TargetImu imu(config, 1);
  TargetState truth;
  for (int k = 0; k < 100; ++k) {
    truth.rate_N_radps = Eigen::Vector3d(0.3, -0.1, 0.2) * (k / config.rate_hz);
    imu.sample(truth);
  }
  EXPECT_LT((imu.filtered().angular_accel_N_radps2 - Eigen::Vector3d(0.3, -0.1, 0.2)).norm(), 1e-9);
  config.estimate_beta = false;
  TargetImu off(config, 1);
  off.sample(truth);
  EXPECT_EQ(off.filtered().angular_accel_N_radps2.norm(), 0.0);  // the paper feeds zero
}

TEST(RelativeEstimate, LatencyReturnsTheTruthFromThatLongAgo) {
  LocalisationConfig config;
  config.position_m = config.velocity_mps = config.attitude_rad = 0.0;
  config.latency_s = 0.03;
  SimulatedLocalisation estimator(config, 1);
  for (int k = 0; k <= 50; ++k) {
    mpc::RelativeState truth;
    truth.p_N_m = {0.01 * k, 0.0, 0.0};
    const mpc::RelativeState e = estimator.estimate(0.01 * k, truth);
    if (k >= 3) {
      EXPECT_NEAR(e.p_N_m.x(), 0.01 * (k - 3), 1e-15) << k;
    }
  }
}

TEST(RelativeEstimate, WorldAndRelativeStatesConvertBothWays) {
  MotionConfig motion;
  motion.type = "deck";
  const TargetState target = TargetMotion(motion, 1).at(4.2);
  mpc::RelativeState relative;
  relative.p_N_m = {-1.5, 0.3, 2.0};
  relative.v_N_mps = {0.4, -0.2, 0.1};
  relative.q_NB = quaternionFromRotationVector({0.2, -0.1, 0.5});
  const mpc::RelativeState back = relativeStateFromWorld(target, worldStateFromRelative(target, relative));
  EXPECT_LT((back.p_N_m - relative.p_N_m).norm(), 1e-14);
  EXPECT_LT((back.v_N_mps - relative.v_N_mps).norm(), 1e-14);
  EXPECT_LT(rotationAngleBetween(back.q_NB, relative.q_NB), 1e-7);
}

TEST(Simulator, SameSeedSameRunBitForBitAndAnotherSeedDiffers) {
  auto run = [](std::uint64_t seed) {
    SimulatorConfig config;
    config.seed = seed;
    config.motion.type = "random";
    Simulator simulator(config);
    mpc::Command command;
    command.rate_B_radps = {0.1, 0.0, 0.2};
    std::vector<double> trace;
    for (int k = 0; k < 100; ++k) {
      simulator.advance(command, 0.01);
      const mpc::RelativeState e = simulator.estimatedRelativeState();
      trace.insert(trace.end(), {e.p_N_m.x(), e.v_N_mps.y(), e.q_NB.z(), simulator.imu().filtered().rate_N_radps.z(),
                                 simulator.quadrotor().position_W_m.z()});
    }
    return trace;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

}  // namespace
}  // namespace coni::sim
