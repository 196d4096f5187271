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

// Yaw and yaw rate that `spec` asks for at this point of the flat output. Along the velocity
// from rest, the heading is the limit of v/|v|: the acceleration's (and its rate half of
// a x j / |a|^2; from rest with no acceleration, the jerk's). Where the direction is undefined (at rest, right above the point) the
// previous yaw is held with zero rate.
// Returns whether the yaw was defined there.
bool yawFor(const YawSpec& spec, const FlatOutput& flat, double previous_yaw_rad, double& yaw_rad,
            double& yaw_rate_radps);

// Throws InputError "thrust X m/s^2 at t = Y s is below Z" where |a - g| < min_thrust_mps2
// (near free fall the attitude is undefined), or where the attitude is singular.
FlatState flatToState(const FlatOutput& flat, double time_s, double min_thrust_mps2 = 0.5);

}  // namespace coni::flatness
