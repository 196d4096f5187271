#include "coni/geometry/contact.hpp"

#include <cmath>

#include "coni/common/rotation.hpp"
#include "coni/geometry/clearance.hpp"

namespace coni::geometry {

// 15 axes: each box's 3 and the 9 cross products, b expressed in a's frame (Gottschalk's OBB
// test); the 1e-12 on |R| keeps near-parallel edges from a false separation.
bool boxesOverlap(const Eigen::Vector3d& ca, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ha, const Eigen::Vector3d& cb,
                  const Eigen::Matrix3d& Rb, const Eigen::Vector3d& hb) {
  const Eigen::Matrix3d R = Ra.transpose() * Rb;  // b's axes in a's frame
  const Eigen::Vector3d t = Ra.transpose() * (cb - ca);
  const Eigen::Matrix3d A = R.cwiseAbs().array() + 1e-12;
  for (int i = 0; i < 3; ++i)
    if (std::abs(t(i)) > ha(i) + A.row(i).dot(hb)) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > ha.dot(A.col(j)) + hb(j)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha(i1) * A(i2, j) + ha(i2) * A(i1, j);
      const double rb = hb(j1) * A(i, j2) + hb(j2) * A(i, j1);
      if (std::abs(t(i2) * R(i1, j) - t(i1) * R(i2, j)) > ra + rb) return false;
    }
  return true;
}

SceneContact::SceneContact(const Scene* scene) : scene_(scene) {
  if (!scene) return;
  body_half_m_ = 0.5 * scene->body.size_m;
  body_radius_m_ = body_half_m_.norm();
  for (const BoxConfig& b : scene->boxes)
    boxes_.push_back({b.name, b.centre_N_m, 0.5 * b.size_m, quaternionFromRotationVector(b.rotation_N_rad).toRotationMatrix(),
                      0.5 * b.size_m.norm(), b.landing_target});
  for (const Box& box : boxes_)
    if (box.landing_target) landing_ = &box;
}

SceneContact::Touch SceneContact::touched(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) const {
  Touch touch;
  if (!scene_) return touch;
  const Eigen::Matrix3d R = q.toRotationMatrix();
  for (const Box& b : boxes_) {
    if ((p - b.centre_N_m).norm() > body_radius_m_ + b.radius_m) continue;
    if (!boxesOverlap(p, R, body_half_m_, b.centre_N_m, b.R_N, b.half_m)) continue;
    if (b.landing_target) touch.on_landing_target = true;
    else if (!touch.object) touch.object = &b.name;
  }
  for (const RingConfig& r : scene_->rings) {
    // Distance of the body's centre from the rim's centre circle: far from it, no contact.
    const Eigen::Vector3d d = p - r.centre_N_m;
    const double axial = d.dot(r.normal_N), radial = (d - axial * r.normal_N).norm();
    const double rim = 0.5 * (r.inner_diameter_m + r.tube_thickness_m);
    if (std::hypot(axial, radial - rim) > body_radius_m_ + 0.5 * r.tube_thickness_m) continue;
    if (!touch.object && ringClearance(scene_->body, Pose{0.0, p, q}, r) <= 0.0) touch.object = &r.name;
  }
  return touch;
}

}  // namespace coni::geometry
