// The estimator's step allocates nothing once it is built: every global operator new in this
// program is counted, and a warm estimator's calls must not make one, on every path (delayed
// measurements and roll-back, a late command, invalid inputs, a dropout, a divergence reset).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "coni/estimation/relative_state_estimator.hpp"
#include "support/counting_new.hpp"

namespace coni::estimation {
namespace {

TEST(EstimatorStep, AllocatesNothing) {
  ASSERT_TRUE(test::counterSeesAllocations());
  EstimatorConfig config;
  config.max_speed_mps = 10.0;
  RelativeStateEstimator estimator(config, 0.02);
  // Inputs made up front by the relative model itself: a target turning, a quadrotor on its
  // axis turning with it and bobbing. 6 s at 200 Hz.
  const int samples = 1200;
  std::vector<mpc::FrameMotion> imu(samples);
  std::vector<mpc::Command> commands(samples);
  std::vector<mpc::RelativeState> truth(samples);
  mpc::RelativeState start;
  start.p_N_m = {0.0, 0.0, 2.0};
  mpc::StateVector x = start.toVector();
  for (int i = 0; i < samples; ++i) {
    const double t = 0.005 * i;
    imu[i].rate_N_radps = {0.0, 0.05 * std::sin(t), 0.4};
    truth[i] = mpc::RelativeState::fromVector(x);
    commands[i].thrust_mps2 = 9.81 + 0.3 * std::sin(2.0 * t);
    commands[i].rate_B_radps = truth[i].q_NB.conjugate() * imu[i].rate_N_radps + 0.05 * Eigen::Vector3d(std::sin(t), std::cos(t), 0.0);
    if (i % 2 == 1) commands[i] = commands[i - 1];  // 100 Hz
    x = mpc::discreteStep(x, commands[i].toVector(), imu[i], 0.005, 1);
  }
  // 75 ms of an IMU reading 150 m/s^2 too much: a divergence and a reset, mid-run.
  for (int i = 700; i < 715; ++i) imu[i].specific_force_N_mps2.x() += 150.0;
  const double nan = std::nan("");
  long before = 0;
  for (int i = 0; i < samples; ++i) {
    if (i == 200) before = test::allocationCount();  // the first second warms up
    const double t = 0.005 * i;
    estimator.addImu(t, imu[i]);
    // 40 ms late, every 20 ms, with and without velocity, and a 0.5 s dropout.
    if (i % 4 == 0 && i >= 8 && !(i >= 400 && i < 500)) estimator.addMeasurement(t - 0.04, truth[i - 8], i % 8 == 0);
    if (i % 2 == 0) {
      estimator.addCommand(t, commands[i]);
      if (i % 50 == 0 && i >= 4) estimator.addCommand(t - 0.02, commands[i - 4]);  // told late: roll-back
      const EstimatorOutput out = estimator.estimate(t);
      EXPECT_TRUE(out.state.toVector().allFinite());
    }
    if (i % 97 == 0) {  // invalid inputs
      estimator.addImu(nan, imu[i]);
      mpc::RelativeState broken;
      broken.p_N_m.x() = nan;
      estimator.addMeasurement(t, broken, true);
      estimator.estimate(nan);
    }
  }
  EXPECT_EQ(test::allocationCount() - before, 0);
  // The paths were taken: a divergence reset (and, as the bad IMU outlasts it, rejections and
  // a re-anchor), and the invalid inputs.
  EXPECT_GE(estimator.counts().resets, 1);
  EXPECT_GT(estimator.counts().measurements_rejected, 0);
  EXPECT_EQ(estimator.counts().invalid_inputs, 3 * 13);
}

}  // namespace
}  // namespace coni::estimation
