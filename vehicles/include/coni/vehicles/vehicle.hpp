#pragma once
// The vehicle description (docs/vehicle-description.md): the one source of a quadrotor's physical facts.
// The simulator flies it (a profile names its vehicle, and any mismatch between the truth and
// this description separately), the controller models it (its rotor drag and its thrust and
// rate limits), and the onboard link scales its thrust with the hover throttle. Shipped:
// vehicles/*.yaml (`paper`, `realistic`), built into the library.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"

namespace coni::vehicles {

// The autopilot's body-rate loop, a PID on the measured rate (derivative on the measurement
// the integral clamped per axis).
struct RateLoopGains {
  Eigen::Vector3d kp_per_s{20.0, 20.0, 8.0};     // angular accel per rate error
  Eigen::Vector3d ki_per_s2{5.0, 5.0, 2.0};    
  Eigen::Vector3d kd{0.0, 0.0, 0.0};
  double integral_limit_rad = 0.3;               // anti-windup clamp
  void visit(ConfigVisitor& v);  // the fields with their ranges
};

// Drag of the body moving through air: rotor drag linear in the body-frame air velocity
// (a = -R diag(k) R^T v_air, mass-normalised), body drag quadratic (a = -c |v_air| v_air).
struct VehicleDrag {
  Eigen::Vector3d rotor_drag_B_per_s = Eigen::Vector3d::Zero();  // kx, ky, kz
  double body_drag_per_m = 0.0;                                   // c = rho Cd A / (2 m)
  void visit(ConfigVisitor& v);  // the fields with their ranges
  bool any() const { return rotor_drag_B_per_s.any() || body_drag_per_m > 0.0; }
};

// What the controller may command: the MPC's input bounds.
struct VehicleLimits {
  double thrust_min_mps2 = 2.0;     // in [0, g)
  double thrust_max_mps2 = 19.9;    // in (g, thrust_to_weight g]: what the rotors give
  double rate_max_xy_radps = 3.14;  // |wx|, |wy|
  double rate_max_z_radps = 3.14;   // |wz|
  void visit(ConfigVisitor& v);
};

// Where each fact comes from: the paper, a datasheet, a published identification, an
// estimate (said so), or a fit from a flight log (docs/vehicle-description.md shows how).
struct VehicleSources {
  std::string mass_kg, thrust_to_weight, hover_throttle, inertia_kgm2, arm_length_m, yaw_torque_per_thrust_m,
      motor_time_constant_s, rate_loop, drag, limits;
  void visit(ConfigVisitor& v);
  // The facts with no source, by key ("mass_kg", ...).
  std::vector<std::string> missing() const;
};

struct VehicleDescription {
  std::string name = "paper";           // what reports call it
  double mass_kg = 0.5918;
  double thrust_to_weight = 2.03;       // all rotors at full thrust over the weight
  double hover_throttle = 0.4926;       // the autopilot's normalised thrust (0..1) that hovers
  Eigen::Vector3d inertia_kgm2{2.3e-3, 2.4e-3, 4.0e-3};  // diagonal, in B
  double arm_length_m = 0.072;          // rotor offset from the centre along x and along y
  double yaw_torque_per_thrust_m = 0.016;  // rotor drag torque per rotor thrust
  double motor_time_constant_s = 0.03;  // first-order lag of each rotor's thrust
  RateLoopGains rate_loop;
  VehicleDrag drag;
  VehicleLimits limits;
  VehicleSources sources;
  void visit(ConfigVisitor& v);
  void validate() const;
  double maxThrust_mps2() const;    // thrust_to_weight g
  double maxRotorThrust_N() const;  // one rotor at full thrust
};

inline constexpr const char* kDefaultVehicle = "paper";
const std::vector<std::string>& shippedVehicleNames();  // paper, realistic
// The shipped vehicle's YAML; throws InputError naming the shipped ones for an unknown name.
const std::string& shippedVehicleYaml(const std::string& name);
// A shipped name, or the path of a vehicle YAML (any text with a '/' or ending in .yaml or
// .yml). Unknown keys, missing files and invalid values are InputErrors naming the source.
VehicleDescription loadVehicle(const std::string& name_or_path);
// Whether `text` names a file rather than a shipped vehicle.
bool namesVehicleFile(const std::string& text);

}  // namespace coni::vehicles
