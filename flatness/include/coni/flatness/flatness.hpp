#pragma once
// Differential flatness of the quadrotor (Mellinger and Kumar): from position, its first
// three derivatives and a yaw with its rate, the attitude, mass-normalised thrust and body
// rates. As in the paper the reference treats N as inertial; the controller handles N's
// motion. Yaw is the ZYX (Rz Ry Rx) yaw: x_B projects onto (cos yaw, sin yaw, 0).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coni::flatness {

struct FlatOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m, in N
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          // m/s^3
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

struct FlatState {
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
  double thrust_mps2 = 0.0;                                  // T = |a - g|
  Eigen::Vector3d rate_B_radps = Eigen::Vector3d::Zero();    // body rates, in B
};

enum class YawMode {
  kConstant,   // yaw_rad as given
  kVelocity,   // along the horizontal velocity
  kFacePoint,  // x_B towards a point (the target's origin, for an orbit)
};

struct YawSpec {
  YawMode mode = YawMode::kConstant;
  double constant_rad = 0.0;
  Eigen::Vector3d point_N_m = Eigen::Vector3d::Zero();
};

// The yaw-free part of the map, as the planner constrains it: the squared thrust |a - g|^2
// and the squared tilt rate |z_B'|^2 = |j x (a - g)|^2 / |a - g|^4, which equals
// wx^2 + wy^2 whatever the yaw (z_B' = wy x_B - wx y_B), with their gradients in a and j.
struct TiltRateMap {
  double thrust_squared = 0.0;
  Eigen::Vector3d dthrust_squared_da = Eigen::Vector3d::Zero();
  double tilt_rate_squared = 0.0;
  Eigen::Vector3d dtilt_rate_squared_da = Eigen::Vector3d::Zero();
  Eigen::Vector3d dtilt_rate_squared_dj = Eigen::Vector3d::Zero();
};
TiltRateMap thrustAndTiltRate(const Eigen::Vector3d& acceleration, const Eigen::Vector3d& jerk);

// The largest yaw rate |psi'| for which |wz| <= rate_z_radps is guaranteed at this flat
// output, for any yaw: |wz| <= (|psi'| + |z_B'| sin(tilt)) / cos(tilt), tilt the angle of z_B
// from vertical (from wz = y_B . x_B' with x_B in the yaw's vertical plane). Negative when
// the tilt alone can exceed the limit.
double yawRateAllowance(const Eigen::Vector3d& acceleration, const Eigen::Vector3d& jerk, double rate_z_radps);

// What a yaw mode asks for at one flat output: the heading, its first two time derivatives,
// and whether it is defined there (not at rest for velocity; not within kFacePointRadius_m
// horizontally of the point for face-point, where the heading to it swings on a centimetre).
// Velocity: psi = atan2(vy, vx); face-point: psi = atan2(dy, dx), d = point - p.
inline constexpr double kFacePointRadius_m = 0.1;
struct YawDemand {
  double yaw_rad = 0.0, rate_radps = 0.0, accel_radps2 = 0.0;
  bool defined = false;
};
YawDemand yawDemand(const YawSpec& spec, const FlatOutput& flat);

// Throws InputError "thrust X m/s^2 at t = Y s is below Z" where |a - g| < min_thrust_mps2
// (near free fall the attitude is undefined), or where the attitude is singular.
FlatState flatToState(const FlatOutput& flat, double time_s, double min_thrust_mps2 = 0.5);

}  // namespace coni::flatness
