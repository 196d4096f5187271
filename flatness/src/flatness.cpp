#include "coni/flatness/flatness.hpp"

#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"

namespace coni::flatness {

bool yawFor(const YawSpec& spec, const FlatOutput& flat, double previous_yaw_rad, double& yaw_rad,
            double& yaw_rate_radps) {
  const Eigen::Vector3d &position = flat.position, &velocity = flat.velocity, &acceleration = flat.acceleration;
  constexpr double kTiny = 1e-6;
  yaw_rad = previous_yaw_rad;
  yaw_rate_radps = 0.0;
  switch (spec.mode) {
    case YawMode::kConstant:
      yaw_rad = spec.constant_rad;
      return true;
    case YawMode::kVelocity: {
      const double planar = velocity.head<2>().squaredNorm();
      if (planar >= kTiny * kTiny) {
        yaw_rad = std::atan2(velocity.y(), velocity.x());
        yaw_rate_radps = (velocity.x() * acceleration.y() - velocity.y() * acceleration.x()) / planar;
        return true;
      }
      // v = a t + j t^2 / 2 + ...: the heading of v tends to that of a, its rate to half a x j / |a|^2.
      const double planar_accel = acceleration.head<2>().squaredNorm();
      if (planar_accel >= kTiny * kTiny) {
        yaw_rad = std::atan2(acceleration.y(), acceleration.x());
        yaw_rate_radps = 0.5 * (acceleration.x() * flat.jerk.y() - acceleration.y() * flat.jerk.x()) / planar_accel;
        return true;
      }
      // From rest with zero acceleration (a minimum-jerk start): v = j t^2 / 2 + ...
      if (flat.jerk.head<2>().squaredNorm() < kTiny * kTiny) return false;
      yaw_rad = std::atan2(flat.jerk.y(), flat.jerk.x());
      return true;
    }
    case YawMode::kFacePoint: {
      const Eigen::Vector3d d = spec.point_N_m - position, d_dot = -velocity;
      const double planar = d.head<2>().squaredNorm();
      if (planar < kTiny * kTiny) return false;
      yaw_rad = std::atan2(d.y(), d.x());
      yaw_rate_radps = (d.x() * d_dot.y() - d.y() * d_dot.x()) / planar;
      return true;
    }
  }
  return false;
}

FlatState flatToState(const FlatOutput& flat, double time_s, double min_thrust_mps2) {
  const Eigen::Vector3d thrust_vector = flat.acceleration - gravity_W();
  const double thrust = thrust_vector.norm();
  if (!(thrust >= min_thrust_mps2)) {
    char text[160];
    std::snprintf(text, sizeof text, "thrust %.4g m/s^2 at t = %.3f s is below %.4g: the attitude is undefined near free fall",
                  thrust, time_s, min_thrust_mps2);
    throw InputError(text);
  }
  const Eigen::Vector3d z = thrust_vector / thrust;
  const Eigen::Vector3d z_dot = (flat.jerk - z * z.dot(flat.jerk)) / thrust;
  const double c = std::cos(flat.yaw_rad), s = std::sin(flat.yaw_rad);
  const Eigen::Vector3d x_c(c, s, 0.0), y_c(-s, c, 0.0);
  const Eigen::Vector3d y_c_dot = -flat.yaw_rate_radps * x_c;
  // x_B in the vertical plane of the yaw direction (ZYX yaw), perpendicular to z_B.
  const Eigen::Vector3d x_raw = y_c.cross(z);
  const double x_norm = x_raw.norm();
  if (x_norm < 1e-6) {
    char text[160];
    std::snprintf(text, sizeof text, "attitude at t = %.3f s is singular: the thrust lies along the yaw's y axis (roll 90 deg)", time_s);
    throw InputError(text);
  }
  const Eigen::Vector3d x = x_raw / x_norm;
  const Eigen::Vector3d x_raw_dot = y_c_dot.cross(z) + y_c.cross(z_dot);
  const Eigen::Vector3d x_dot = (x_raw_dot - x * x.dot(x_raw_dot)) / x_norm;
  const Eigen::Vector3d y = z.cross(x);
  const Eigen::Vector3d y_dot = z_dot.cross(x) + z.cross(x_dot);

  Eigen::Matrix3d R;
  R << x, y, z;
  FlatState state;
  state.q_NB = Eigen::Quaterniond(R).normalized();
  state.thrust_mps2 = thrust;
  // [w]x = R^T R_dot: w = (z . y_dot, x . z_dot, y . x_dot).
  state.rate_B_radps = {z.dot(y_dot), x.dot(z_dot), y.dot(x_dot)};
  return state;
}

}  // namespace coni::flatness
