#include "coni/flatness/flatness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"

namespace coni::flatness {

TiltRateMap thrustAndTiltRate(const Eigen::Vector3d& acceleration, const Eigen::Vector3d& jerk) {
  const Eigen::Vector3d f = acceleration - gravity_W(), &j = jerk;
  TiltRateMap map;
  const double f2 = f.squaredNorm();
  map.thrust_squared = f2;
  map.dthrust_squared_da = 2.0 * f;
  // N = |c|^2 with c = j x f, D = |f|^4: dN/dj = 2 f x c, dN/df = 2 c x j, dD/df = 4 |f|^2 f.
  const Eigen::Vector3d c = j.cross(f);
  const double N = c.squaredNorm(), D = f2 * f2;
  map.tilt_rate_squared = N / D;
  map.dtilt_rate_squared_dj = 2.0 * f.cross(c) / D;
  map.dtilt_rate_squared_da = 2.0 * c.cross(j) / D - N * 4.0 * f2 * f / (D * D);
  return map;
}

double yawRateAllowance(const Eigen::Vector3d& acceleration, const Eigen::Vector3d& jerk, double rate_z_radps) {
  const Eigen::Vector3d f = acceleration - gravity_W();
  const double thrust = f.norm();
  if (!(thrust > 0.0)) return -1.0;
  const double cos_tilt = f.z() / thrust;
  if (!(cos_tilt > 0.0)) return -1.0;
  const double sin_tilt = std::sqrt(std::max(0.0, 1.0 - cos_tilt * cos_tilt));
  const double tilt_rate = jerk.cross(f).norm() / (thrust * thrust);
  return rate_z_radps * cos_tilt - tilt_rate * sin_tilt;
}

YawDemand yawDemand(const YawSpec& spec, const FlatOutput& flat) {
  constexpr double kTiny = 1e-6;
  YawDemand demand;
  // psi = atan2(y, x) of a planar vector u(t): psi' = (u x u')_z / |u|^2,
  // psi'' = (u x u'')_z / |u|^2 - 2 psi' (u . u') / |u|^2.
  auto of = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& u1, const Eigen::Vector3d& u2, double below) {
    const double n = u.head<2>().squaredNorm();
    if (!(n >= below * below)) return;
    demand.defined = true;
    demand.yaw_rad = std::atan2(u.y(), u.x());
    demand.rate_radps = (u.x() * u1.y() - u.y() * u1.x()) / n;
    demand.accel_radps2 = (u.x() * u2.y() - u.y() * u2.x()) / n - 2.0 * demand.rate_radps * (u.x() * u1.x() + u.y() * u1.y()) / n;
  };
  switch (spec.mode) {
    case YawMode::kConstant:
      demand.defined = true;
      demand.yaw_rad = spec.constant_rad;
      break;
    case YawMode::kVelocity:
      of(flat.velocity, flat.acceleration, flat.jerk, kTiny);
      break;
    case YawMode::kFacePoint:
      of(spec.point_N_m - flat.position, -flat.velocity, -flat.acceleration, kFacePointRadius_m);
      break;
  }
  return demand;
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
