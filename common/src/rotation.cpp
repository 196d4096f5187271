#include "coni/common/rotation.hpp"

#include <cmath>

namespace coni {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(),
       v.z(), 0.0, -v.x(),
       -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& rotation_vector_rad) {
  const double angle = rotation_vector_rad.norm();
  const double half = 0.5 * angle;
  // Both taken before the branch, so that the compiler makes them one sincos call (the
  // same values as sin and cos apart) rather than two calls.
  const double sin_half = std::sin(half), cos_half = std::cos(half);
  // sin(half)/angle, by its Taylor series below where the division loses digits.
  const double scale = angle < 1e-6 ? 0.5 - angle * angle / 48.0 : sin_half / angle;
  const Eigen::Vector3d xyz = scale * rotation_vector_rad;
  return {cos_half, xyz.x(), xyz.y(), xyz.z()};
}

Eigen::Vector3d rotationVectorFromQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Eigen::Vector3d xyz = q.vec();
  const double sin_half = xyz.norm();
  // atan2 keeps full precision near 0 and near pi, where acos(w) would not.
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  if (sin_half < 1e-12) return 2.0 * xyz;  // angle/sin(half) -> 2
  return (angle / sin_half) * xyz;
}

double rotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return rotationVectorFromQuaternion(a.conjugate() * b).norm();
}

Eigen::Quaterniond quaternionFromYawPitchRoll(double yaw_rad, double pitch_rad, double roll_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()));
}

}  // namespace coni
