#pragma once
// The quadrotor as a rigid body in W, driven by a command (T, w_B). Two modes:
//  - "ideal": the commanded thrust and body rates act exactly;
//  - "rate-loop": the paper's low-level controller, a body-rate PID with a mixer, four
//    rotors with first-order lag and thrust limits, and the rotational dynamics.
// The realistic effects (sim/effects.hpp) act in both modes where they are forces on the
// body (drag, wind, ground effect, skid contact, mass and thrust-coefficient error); those
// that act through the rate loop (its gyro, thrust curve, centre of gravity, a lost rotor)
// in rate-loop mode only.
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/effects.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

struct QuadrotorConfig {
  std::string mode = "rate-loop";                        // "rate-loop" or "ideal"
  double mass_kg = 0.5918;                               // the paper's quadrotor; in [0.05, 50]
  double thrust_to_weight = 2.03;                        // all rotors at full thrust / weight; in (1, 10]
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
  Eigen::Vector4d rotor_thrust_N = Eigen::Vector4d::Zero();  // rate-loop mode only (as commanded, lagged)
  double thrust_mps2 = 0.0;                                  // actual collective thrust / nominal mass
  double contact_force_N = 0.0;                              // total normal force of the skids on the deck
  double lowest_skid_height_m = 0.0;                         // of the skids above the deck plane z_N = 0
};

// The effects that act on the body (sim/effects.hpp); all off by default.
struct QuadrotorEffects {
  DragConfig drag;
  MismatchConfig mismatch;
  RateGyroConfig rate_gyro;
  GroundEffectConfig ground_effect;
  ContactConfig contact;
};

// What the world gives the body over one step.
struct Environment {
  Eigen::Vector3d wind_W_mps = Eigen::Vector3d::Zero();
  const TargetState* deck = nullptr;  // the deck (N) at the step's start; null: no deck
  Eigen::Vector4d rotor_factor = Eigen::Vector4d::Ones();  // 1 - lost fraction, per rotor
};

class Quadrotor {
 public:
  // Rotors start at hover thrust. Throws InputError for an invalid config. `seed` drives the
  // rate loop's gyro noise.
  Quadrotor(const QuadrotorConfig& config, const QuadrotorState& initial, const QuadrotorEffects& effects = {},
            std::uint64_t seed = 0);
  // Holds `command` for h_s (one RK4 step; the rate loop updates once per call).
  void step(const mpc::Command& command, double h_s, const Environment& environment = {});
  const QuadrotorState& state() const { return state_; }
  const QuadrotorConfig& config() const { return config_; }

 private:
  QuadrotorConfig config_;
  QuadrotorEffects effects_;
  bool ideal_;
  double true_mass_kg_;
  Eigen::Matrix4d true_allocation_;     // with the centre-of-gravity offset
  RandomStream gyro_noise_;
  Eigen::Matrix4d allocation_;          // [F; tau] = allocation_ * rotor thrusts
  Eigen::Matrix4d allocation_inverse_;
  Eigen::Vector3d rate_error_integral_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_rate_B_radps_ = Eigen::Vector3d::Zero();
  QuadrotorState state_;
};

}  // namespace coni::sim
