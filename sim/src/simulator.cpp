#include "coni/sim/simulator.hpp"

#include <cmath>

#include "coni/common/rotation.hpp"

namespace coni::sim {
namespace {

const SimulatorConfig& validated(const SimulatorConfig& config) {
  config.validate();
  return config;
}

}  // namespace

void SimulatorConfig::visit(ConfigVisitor& v) {
  v.field("seed", seed, "every random draw of a run follows from it");
  v.field("step_s", step_s, "world integration step (RK4) and rate-loop period");
  v.field("initial_position_N_m", initial_position_N_m, "quadrotor start relative to the target, in N");
  v.field("initial_velocity_N_mps", initial_velocity_N_mps, "its relative velocity dp/dt in N");
  v.field("initial_rotation_N_rad", initial_rotation_N_rad, "rotation vector of its attitude q_NB");
  v.section("motion", motion, "the target's motion in W");
  v.section("quadrotor", quadrotor, "the agent's body and low-level rate loop");
  v.section("imu", imu, "the target IMU and its filter");
  v.section("estimate", estimate, "noise and latency of the relative estimate");
}

void SimulatorConfig::validate() const {
  requireField(step_s > 0.0 && step_s <= 0.01, "step_s", "in (0, 0.01]", step_s);
  motion.validate();
  quadrotor.validate();
  imu.validate();
  estimate.validate();
  const double imu_steps = 1.0 / (imu.rate_hz * step_s);
  if (std::abs(imu_steps - std::round(imu_steps)) > 1e-9 || std::round(imu_steps) < 1.0)
    throw InputError("imu.rate_hz: the IMU period must be a whole number of steps of " + formatNumber(step_s) +
                     " s, got " + formatNumber(imu.rate_hz) + " Hz");
}

Simulator::Simulator(const SimulatorConfig& config)
    : config_(validated(config)),
      motion_(config.motion, deriveSeed(config.seed, 1)),
      target_(motion_.at(0.0)),
      quadrotor_(config.quadrotor,
                 worldStateFromRelative(target_, mpc::RelativeState{config.initial_position_N_m, config.initial_velocity_N_mps,
                                                                    quaternionFromRotationVector(config.initial_rotation_N_rad)})),
      imu_(config.imu, deriveSeed(config.seed, 2)),
      estimator_(config.estimate, deriveSeed(config.seed, 3)),
      imu_period_steps_(std::lround(1.0 / (config.imu.rate_hz * config.step_s))) {
  imu_.sample(target_);
}

void Simulator::advance(const mpc::Command& command, double duration_s) {
  const long steps = std::lround(duration_s / config_.step_s);
  for (long i = 0; i < steps; ++i) {
    quadrotor_.step(command, config_.step_s);
    ++step_count_;
    target_ = motion_.at(time_s());
    if (step_count_ % imu_period_steps_ == 0) imu_.sample(target_);
  }
}

}  // namespace coni::sim
