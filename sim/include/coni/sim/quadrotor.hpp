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
#include "coni/vehicles/vehicle.hpp"

namespace coni::sim {

// How the simulator flies the vehicle; its physical facts are the vehicle description's
// (vehicles/vehicle.hpp), never copied here.
struct QuadrotorConfig {
  std::string mode = "rate-loop";  // "rate-loop" or "ideal"
  void visit(ConfigVisitor& v);
  void validate() const;
};

// World-frame truth of the quadrotor.
struct QuadrotorState {
  Eigen::Vector3d position_W_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_W_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_B_radps = Eigen::Vector3d::Zero();    // actual body rate
  Eigen::Vector4d rotor_thrust_N = Eigen::Vector4d::Zero();  // rate-loop mode only (as commanded, lagged)
  double thrust_mps2 = 0.0;                                  // actual collective thrust force / true mass
  double contact_force_N = 0.0;                              // total normal force of the skids on the deck
  double lowest_skid_height_m = 0.0;                         // of the skids above the deck plane z_N = 0
};

// The effects that act on the body (sim/effects.hpp); all off by default. Drag is the
// vehicle's own (its description).
struct QuadrotorEffects {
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
  // Rotors start at hover thrust. Throws InputError for an invalid config or vehicle. `seed`
  // drives the rate loop's gyro noise.
  Quadrotor(const QuadrotorConfig& config, const vehicles::VehicleDescription& vehicle, const QuadrotorState& initial,
            const QuadrotorEffects& effects = {}, std::uint64_t seed = 0);
  // Holds `command` for h_s (one RK4 step; the rate loop updates once per call).
  void step(const mpc::Command& command, double h_s, const Environment& environment = {});
  // Restarts the body at `state` as the constructor starts it (rotors at hover, the rate
  // loop's integral and memory cleared): a body held from outside (the vehicle simulator's pilot).
  void reset(const QuadrotorState& state);
  const QuadrotorState& state() const { return state_; }
  const QuadrotorConfig& config() const { return config_; }
  const vehicles::VehicleDescription& vehicle() const { return vehicle_; }

 private:
  void restart(const QuadrotorState& initial);
  double actualThrust_mps2(const Eigen::Vector4d& rotor_thrust_N, const Eigen::Vector4d& rotor_factor, double ground_gain) const;
  QuadrotorConfig config_;
  vehicles::VehicleDescription vehicle_;
  QuadrotorEffects effects_;
  bool ideal_;
  double true_mass_kg_;
  Eigen::Matrix4d true_allocation_;     // with the centre-of-gravity offset
  RandomStream gyro_noise_;
  Eigen::Matrix4d allocation_;          // [F; tau] = allocation_ * rotor thrusts
  Eigen::Matrix4d allocation_inverse_;
  Eigen::Vector3d rate_error_integral_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_rate_B_radps_ = Eigen::Vector3d::Zero();
  // What the vehicle and the effects decide for the body's whole life, taken once instead of
  // at every step (the same values: the description and the effects never change).
  bool use_drag_ = false, gyro_effects_ = false, mismatch_ = false;
  double max_rotor_N_ = 0.0, mass_ratio_ = 1.0;  // the nominal mass over the true
  QuadrotorState state_;
};

}  // namespace coni::sim
