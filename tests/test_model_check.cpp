// The relative model against the independent world-frame simulation, on every motion.
#include <gtest/gtest.h>

#include "coni/common/rotation.hpp"
#include "coni/sim/model_check.hpp"

namespace coni::sim {
namespace {

class ModelAgainstWorld : public ::testing::TestWithParam<std::string> {};

TEST_P(ModelAgainstWorld, AgreeToOneMicrometreOverTenSeconds) {
  // Both sides are RK4 with 1 ms steps on smooth inputs: their error is O(h^4) ~ 1e-12, so
  // 1e-6 m, m/s, rad is loose for round-off yet tight against any wrong term of the model.
  SimulatorConfig config;
  config.motion.type = GetParam();
  const ModelCheckResult result = runModelCheck(config, 10.0);
  EXPECT_EQ(result.steps, 10000);
  EXPECT_LT(result.max_position_error_m, 1e-6);
  EXPECT_LT(result.max_velocity_error_mps, 1e-6);
  EXPECT_LT(result.max_attitude_error_rad, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Motions, ModelAgainstWorld, ::testing::Values("still", "circle", "s-curve", "random", "deck"));

TEST(ModelCheck, TheCheckSeesAModelThatLeavesOutTheFramesRotation) {
  // The same loop as runModelCheck, but the model is told the frame does not rotate: the
  // Coriolis and centrifugal terms go missing and the check must show it, by far.
  SimulatorConfig config;
  config.motion.type = "circle";
  config.quadrotor.mode = "ideal";
  Simulator simulator(config);
  mpc::StateVector x = simulator.trueRelativeState().toVector();
  const double h = config.step_s;
  for (int k = 0; k < 3000; ++k) {
    const mpc::Command command = modelCheckCommand(k * h);
    x = mpc::rk4Step(x, command.toVector(), h, [&](double tau) {
      mpc::FrameMotion imu = simulator.motion().at(k * h + tau).exactImu();
      imu.rate_N_radps.setZero();
      imu.angular_accel_N_radps2.setZero();
      return imu;
    });
    simulator.advance(command, h);
  }
  EXPECT_GT((mpc::RelativeState::fromVector(x).p_N_m - simulator.trueRelativeState().p_N_m).norm(), 0.1);
}

}  // namespace
}  // namespace coni::sim
