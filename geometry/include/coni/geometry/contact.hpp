#pragma once
// Contact of the quadrotor's body with a scene at one pose, for a flight's collision check at
// each step: cheap and exact enough to end a flight, where clearance.hpp measures distances.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/geometry/scene.hpp"

namespace coni::geometry {

// Separating-axis test of two oriented boxes (centres, rotations whose columns are the box
// axes, half extents): true when they overlap or touch.
bool boxesOverlap(const Eigen::Vector3d& centre_a, const Eigen::Matrix3d& R_a, const Eigen::Vector3d& half_a,
                  const Eigen::Vector3d& centre_b, const Eigen::Matrix3d& R_b, const Eigen::Vector3d& half_b);

// A scene's objects prepared once for the per-pose query.
class SceneContact {
 public:
  struct Box {
    std::string name;
    Eigen::Vector3d centre_N_m, half_m;
    Eigen::Matrix3d R_N;
    double radius_m;  // half the diagonal: beyond it from the centre, no contact
    bool landing_target;
  };
  struct Touch {
    const std::string* object = nullptr;  // the first object touched other than the landing target (null: none)
    bool on_landing_target = false;
  };

  explicit SceneContact(const Scene* scene);  // null: no scene, nothing is ever touched
  SceneContact(const SceneContact&) = delete;  // landingTarget() points into its own boxes
  SceneContact& operator=(const SceneContact&) = delete;
  Touch touched(const Eigen::Vector3d& p_N_m, const Eigen::Quaterniond& q_NB) const;
  const Box* landingTarget() const { return landing_; }  // null: the scene has none

 private:
  const Scene* scene_ = nullptr;
  std::vector<Box> boxes_;
  Eigen::Vector3d body_half_m_ = Eigen::Vector3d::Zero();
  double body_radius_m_ = 0.0;
  const Box* landing_ = nullptr;
};

}  // namespace coni::geometry
