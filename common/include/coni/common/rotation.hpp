#pragma once
// Rotations and quaternions. Hamilton convention, q_AB rotates B coordinates into A;
// printed and stored as (w, x, y, z). Eigen's Quaterniond(w, x, y, z) is the same
// convention; beware that its coeffs() are ordered (x, y, z, w).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coni {

// [v]x, so that skew(a) * b == a.cross(b).
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

// exp: the rotation by angle norm(v) about v / norm(v); exact also for tiny angles.
Eigen::Quaterniond quaternionFromRotationVector(const Eigen::Vector3d& rotation_vector_rad);

// log: the rotation vector of the shortest rotation equal to q (angle in [0, pi]).
Eigen::Vector3d rotationVectorFromQuaternion(const Eigen::Quaterniond& q);

// Angle in [0, pi] of the rotation that takes a to b; q and -q are the same attitude.
double rotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// R = Rz(yaw) Ry(pitch) Rx(roll), all in rad.
Eigen::Quaterniond quaternionFromYawPitchRoll(double yaw_rad, double pitch_rad, double roll_rad);

// Left and right Hamilton-product matrices on (w, x, y, z) vectors: q (x) r = left(q) r = right(r) q.
// Inline: the simulator's rate loop builds one per RK4 stage (80 000 in a 20 s flight), where
// an out-of-line call with its matrix in memory cost about 3 % of the simulator.
inline Eigen::Matrix4d quaternionLeftMatrix(const Eigen::Vector4d& q_wxyz) {
  const Eigen::Vector4d& q = q_wxyz;
  Eigen::Matrix4d m;
  m << q(0), -q(1), -q(2), -q(3),
       q(1),  q(0), -q(3),  q(2),
       q(2),  q(3),  q(0), -q(1),
       q(3), -q(2),  q(1),  q(0);
  return m;
}
inline Eigen::Matrix4d quaternionRightMatrix(const Eigen::Vector4d& r_wxyz) {
  const Eigen::Vector4d& r = r_wxyz;
  Eigen::Matrix4d m;
  m << r(0), -r(1), -r(2), -r(3),
       r(1),  r(0),  r(3), -r(2),
       r(2), -r(3),  r(0),  r(1),
       r(3),  r(2), -r(1),  r(0);
  return m;
}

inline Eigen::Vector4d toWxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
inline Eigen::Quaterniond fromWxyz(const Eigen::Vector4d& q) { return {q(0), q(1), q(2), q(3)}; }

}  // namespace coni
