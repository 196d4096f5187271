// The world-frame quadrotor: closed-form cases in ideal mode, and the rate loop doing what
// the paper's low-level controller must (track rates, hover, respect its thrust limit).
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/sim/quadrotor.hpp"

namespace coni::sim {
namespace {

const vehicles::VehicleDescription paper;  // the paper's vehicle (vehicles/paper.yaml)

QuadrotorConfig configOf(const std::string& mode) {
  QuadrotorConfig config;
  config.mode = mode;
  return config;
}

TEST(Quadrotor, IdealFreeFallIsParabolic) {
  QuadrotorState start;
  start.position_W_m = {0.0, 0.0, 100.0};
  start.velocity_W_mps = {1.0, 0.0, 2.0};
  Quadrotor quadrotor(configOf("ideal"), paper, start);
  mpc::Command off;
  off.thrust_mps2 = 0.0;
  for (int k = 0; k < 1000; ++k) quadrotor.step(off, 0.001);
  const double t = 1.0;
  EXPECT_NEAR(quadrotor.state().position_W_m.z(), 100.0 + 2.0 * t - 0.5 * kGravity_mps2 * t * t, 1e-10);
  EXPECT_NEAR(quadrotor.state().position_W_m.x(), 1.0 * t, 1e-12);
}

TEST(Quadrotor, IdealConstantRateTurnsByRateTimesTime) {
  Quadrotor quadrotor(configOf("ideal"), paper, QuadrotorState{});
  mpc::Command command;
  command.rate_B_radps = {0.0, 0.0, 0.7};
  for (int k = 0; k < 2000; ++k) quadrotor.step(command, 0.001);
  EXPECT_LT(rotationAngleBetween(quadrotor.state().q_WB, quaternionFromRotationVector({0.0, 0.0, 1.4})), 1e-12);
  EXPECT_LT(quadrotor.state().position_W_m.norm(), 1e-12);  // yawing at hover thrust: no drift
}

TEST(Quadrotor, RateLoopTracksAStepInBodyRates) {
  Quadrotor quadrotor(configOf("rate-loop"), paper, QuadrotorState{});
  mpc::Command command;
  command.rate_B_radps = {1.0, -0.5, 0.8};
  for (int k = 0; k < 400; ++k) quadrotor.step(command, 0.001);
  // After 0.4 s (many closed-loop time constants of the default gains) within 3 %.
  EXPECT_LT((quadrotor.state().rate_B_radps - command.rate_B_radps).norm(), 0.03 * command.rate_B_radps.norm());
}

TEST(Quadrotor, RateLoopHoversInPlace) {
  Quadrotor quadrotor(configOf("rate-loop"), paper, QuadrotorState{});
  for (int k = 0; k < 2000; ++k) quadrotor.step(mpc::Command{}, 0.001);
  EXPECT_LT(quadrotor.state().position_W_m.norm(), 1e-9);
  EXPECT_NEAR(quadrotor.state().thrust_mps2, kGravity_mps2, 1e-9);
}

TEST(Quadrotor, ThrustSaturatesAtTheThrustToWeightRatio) {
  const QuadrotorConfig config = configOf("rate-loop");
  Quadrotor quadrotor(config, paper, QuadrotorState{});
  mpc::Command full;
  full.thrust_mps2 = 40.0;  // beyond what the rotors give
  for (int k = 0; k < 500; ++k) quadrotor.step(full, 0.001);
  EXPECT_NEAR(quadrotor.state().thrust_mps2, paper.thrust_to_weight * kGravity_mps2, 1e-2);
}

TEST(Quadrotor, MotorLagDelaysThrustByItsTimeConstant) {
  const QuadrotorConfig config = configOf("rate-loop");
  Quadrotor quadrotor(config, paper, QuadrotorState{});
  mpc::Command more;
  more.thrust_mps2 = 12.0;
  const int steps = static_cast<int>(std::round(paper.motor_time_constant_s / 0.001));
  for (int k = 0; k < steps; ++k) quadrotor.step(more, 0.001);
  // First-order lag: after one time constant 1 - 1/e of the step is done.
  const double expected = kGravity_mps2 + (12.0 - kGravity_mps2) * (1.0 - std::exp(-1.0));
  EXPECT_NEAR(quadrotor.state().thrust_mps2, expected, 1e-3);
}

TEST(Quadrotor, InvalidConfigIsRejected) {
  EXPECT_THROW(Quadrotor(configOf("turbo"), paper, QuadrotorState{}), InputError);
  vehicles::VehicleDescription weak;
  weak.thrust_to_weight = 0.9;
  EXPECT_THROW(Quadrotor(configOf("ideal"), weak, QuadrotorState{}), InputError);
}

}  // namespace
}  // namespace coni::sim
