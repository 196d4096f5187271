#pragma once
// A scene of objects fixed in the target frame N (docs/scene.md): rings, boxes (the
// vehicle's body, posts, the landing pad), and the quadrotor's body as an oriented box.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"

namespace coni::geometry {

struct RingConfig {
  std::string name;
  Eigen::Vector3d centre_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_N = Eigen::Vector3d::UnitX();  // the axis through the opening (normalised on load)
  double inner_diameter_m = 0.42;                       // the paper's rings
  double tube_thickness_m = 0.02;                       // the rim's tube diameter
  bool required = true;                                 // a path that misses it fails the check
  void visit(ConfigVisitor& v);
  void validate() const;  // named, a non-zero normal
};

struct BoxConfig {
  std::string name;
  Eigen::Vector3d centre_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();            // full edge lengths along the box axes
  Eigen::Vector3d rotation_N_rad = Eigen::Vector3d::Zero();    // rotation vector of the box axes in N
  bool landing_target = false;  // the pad: contact allowed, and a flight's touchdown must be on it (at most one)
  void visit(ConfigVisitor& v);
  void validate() const;  // named
};

struct BodyConfig {
  // The paper's 203.9 x 197.5 mm frame; 80 mm tall (propeller guards to battery).
  Eigen::Vector3d size_m{0.2039, 0.1975, 0.08};
  void visit(ConfigVisitor& v);
};

struct Scene {
  std::string name;
  std::vector<RingConfig> rings;
  std::vector<BoxConfig> boxes;
  BodyConfig body;
  double margin_m = 0.05;  // a clearance below this fails the check
  void visit(ConfigVisitor& v);
  void validate() const;
};

// Reads and validates a scene file; errors name the file, the field and the value.
Scene loadScene(const std::string& path, const std::vector<ConfigOverride>& overrides = {});
// The same from a scene file's bytes read once (`source` names it in messages).
Scene parseScene(const std::string& yaml_text, const std::string& source);

}  // namespace coni::geometry
