#pragma once
// The world-frame simulation: the target and the quadrotor integrated independently in W,
// the target IMU and the relative estimate derived from them. It never uses the relative
// model, so that it can test it.
#include <cstdint>

#include "coni/common/config.hpp"
#include "coni/sim/quadrotor.hpp"
#include "coni/sim/relative_estimate.hpp"
#include "coni/sim/target_imu.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

struct SimulatorConfig {
  std::uint64_t seed = 1;                    // every random draw of a run follows from it
  double step_s = 0.001;                     // world integration step (RK4) and rate-loop period
  Eigen::Vector3d initial_position_N_m{-1.0, 0.0, 2.0};  // quadrotor start, relative to the target
  Eigen::Vector3d initial_velocity_N_mps = Eigen::Vector3d::Zero();  // its dp/dt in N
  Eigen::Vector3d initial_rotation_N_rad = Eigen::Vector3d::Zero();  // rotation vector of its q_NB
  MotionConfig motion;
  QuadrotorConfig quadrotor;
  ImuConfig imu;
  EstimateNoiseConfig estimate;
  void visit(ConfigVisitor& v);
  void validate() const;
};

class Simulator {
 public:
  explicit Simulator(const SimulatorConfig& config);  // throws InputError for an invalid config
  // Holds `command` for duration_s (a whole number of steps), sampling the IMU on its clock.
  void advance(const mpc::Command& command, double duration_s);

  double time_s() const { return step_count_ * config_.step_s; }
  const TargetState& target() const { return target_; }
  const QuadrotorState& quadrotor() const { return quadrotor_.state(); }
  mpc::RelativeState trueRelativeState() const { return relativeStateFromWorld(target_, quadrotor_.state()); }
  // Draws fresh estimate noise: call once per control step.
  mpc::RelativeState estimatedRelativeState() { return estimator_.estimate(time_s(), trueRelativeState()); }
  const TargetImu& imu() const { return imu_; }
  const TargetMotion& motion() const { return motion_; }
  const SimulatorConfig& config() const { return config_; }

 private:
  SimulatorConfig config_;
  TargetMotion motion_;
  TargetState target_;
  Quadrotor quadrotor_;
  TargetImu imu_;
  RelativeEstimator estimator_;
  long step_count_ = 0;
  long imu_period_steps_;
};

}  // namespace coni::sim
