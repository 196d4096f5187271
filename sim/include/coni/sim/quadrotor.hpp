#pragma once
// The quadrotor as a rigid body in W, driven by a command (T, w_B). Two modes:
//  - "ideal": the commanded thrust and body rates act exactly;
//  - "rate-loop": the paper's low-level controller, a body-rate PID with a mixer, four
//    rotors with first-order lag and thrust limits, and the rotational dynamics.
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"

namespace coni::sim {

struct QuadrotorConfig {
  std::string mode = "rate-loop";                        // "rate-loop" or "ideal"
  double mass_kg = 0.5918;                               // the paper's quadrotor
  double thrust_to_weight = 2.03;                        // all rotors at full thrust / weight
  Eigen::Vector3d inertia_kgm2{2.3e-3, 2.4e-3, 4.0e-3};  // diagonal, in B
  double arm_length_m = 0.072;                           // rotor offset along x and along y
  double yaw_torque_per_thrust_m = 0.016;                // rotor drag torque / rotor thrust
  double motor_time_constant_s = 0.03;                   // first-order lag of each rotor's thrust
  Eigen::Vector3d rate_kp_per_s{20.0, 20.0, 8.0};        // rate PID: angular accel per rate error
  Eigen::Vector3d rate_ki_per_s2{5.0, 5.0, 2.0};
  Eigen::Vector3d rate_kd{0.0, 0.0, 0.0};
  double rate_integral_limit_rad = 0.3;                  // anti-windup clamp on the integral, per axis
  void visit(ConfigVisitor& v);
  void validate() const;
  double maxRotorThrust_N() const;
};

// World-frame truth of the quadrotor.
struct QuadrotorState {
  Eigen::Vector3d position_W_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_W_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_B_radps = Eigen::Vector3d::Zero();    // actual body rate
  Eigen::Vector4d rotor_thrust_N = Eigen::Vector4d::Zero();  // rate-loop mode only
  double thrust_mps2 = 0.0;                                  // actual collective thrust / mass
};

class Quadrotor {
 public:
  // Rotors start at hover thrust. Throws InputError for an invalid config.
  Quadrotor(const QuadrotorConfig& config, const QuadrotorState& initial);
  // Holds `command` for h_s (one RK4 step; the rate loop updates once per call).
  void step(const mpc::Command& command, double h_s);
  const QuadrotorState& state() const { return state_; }
  const QuadrotorConfig& config() const { return config_; }

 private:
  QuadrotorConfig config_;
  bool ideal_;
  Eigen::Matrix4d allocation_;          // [F; tau] = allocation_ * rotor thrusts
  Eigen::Matrix4d allocation_inverse_;
  Eigen::Vector3d rate_error_integral_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_rate_B_radps_ = Eigen::Vector3d::Zero();
  QuadrotorState state_;
};

}  // namespace coni::sim
