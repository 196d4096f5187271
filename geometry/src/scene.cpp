#include "coni/geometry/scene.hpp"

#include <cmath>

namespace coni::geometry {

void RingConfig::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.field("centre_N_m", centre_N_m, "centre of the opening, in N");
  v.field("normal_N", normal_N, "axis through the opening, in N");
  v.field("inner_diameter_m", inner_diameter_m, "diameter of the opening");
  v.field("tube_thickness_m", tube_thickness_m, "diameter of the rim's tube");
  v.field("required", required, "a path that does not pass through it fails the check");
}

void BoxConfig::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.field("centre_N_m", centre_N_m, "in N");
  v.field("size_m", size_m, "full edge lengths along the box's own axes");
  v.field("rotation_N_rad", rotation_N_rad, "rotation vector from N's axes to the box's");
  v.field("landing_target", landing_target, "the pad: contact allowed, a touchdown must be on it (at most one box)");
}

void BodyConfig::visit(ConfigVisitor& v) { v.field("size_m", size_m, "the quadrotor as a box in B: x, y, z edge lengths"); }

void Scene::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.list("rings", rings, "rings fixed to the target");
  v.list("boxes", boxes, "boxes fixed to the target: the vehicle's body, posts, the pad");
  v.section("body", body, "the quadrotor's body");
  v.field("margin_m", margin_m, "a clearance below this fails the check", Range::closed(0.0, 100.0));
}

namespace {

// Physical ranges (docs/scene.md): a scene is a vehicle's surroundings, not the planet.
constexpr double kMaxCoordinate_m = 1e4;  // |centre_N_m| per axis
constexpr double kMaxSize_m = 1e3;        // box edges
constexpr double kMaxRotation_rad = 1e3;  // |rotation_N_rad|: more is no physical rotation vector

void requireCoordinates(const Eigen::Vector3d& v, const std::string& field) {
  for (int k = 0; k < 3; ++k)
    requireField(std::abs(v(k)) <= kMaxCoordinate_m, field, "within 1e4 m on each axis", v(k));
}

}  // namespace

void Scene::validate() const {
  for (std::size_t i = 0; i < rings.size(); ++i) {
    const RingConfig& r = rings[i];
    const std::string at = "rings[" + std::to_string(i) + "]";
    if (r.name.empty()) throw InputError(at + ".name: must be given");
    requireCoordinates(r.centre_N_m, at + ".centre_N_m");
    for (int k = 0; k < 3; ++k)
      requireField(std::abs(r.normal_N(k)) <= kMaxCoordinate_m, at + ".normal_N", "components within 1e4", r.normal_N(k));
    requireField(r.normal_N.norm() > 1e-9, at + ".normal_N", "a non-zero vector", r.normal_N.norm());
    requireField(r.inner_diameter_m > 0.0 && r.inner_diameter_m <= 100.0, at + ".inner_diameter_m", "in (0, 100] m", r.inner_diameter_m);
    requireField(r.tube_thickness_m >= 0.0 && r.tube_thickness_m <= 10.0, at + ".tube_thickness_m", "in [0, 10] m", r.tube_thickness_m);
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const BoxConfig& b = boxes[i];
    const std::string at = "boxes[" + std::to_string(i) + "]";
    if (b.name.empty()) throw InputError(at + ".name: must be given");
    requireCoordinates(b.centre_N_m, at + ".centre_N_m");
    for (int k = 0; k < 3; ++k)
      requireField(b.size_m(k) > 0.0 && b.size_m(k) <= kMaxSize_m, at + ".size_m", "in (0, 1e3] m on each axis", b.size_m(k));
    for (int k = 0; k < 3; ++k)
      requireField(std::abs(b.rotation_N_rad(k)) <= kMaxRotation_rad, at + ".rotation_N_rad", "within 1e3 rad on each axis",
                   b.rotation_N_rad(k));
  }
  int landing_targets = 0;
  for (const BoxConfig& b : boxes) landing_targets += b.landing_target;
  requireField(landing_targets <= 1, "boxes[].landing_target", "true on at most one box", landing_targets);
  for (int k = 0; k < 3; ++k) requireField(body.size_m(k) > 0.0 && body.size_m(k) <= 10.0, "body.size_m", "in (0, 10] m on each axis", body.size_m(k));
}

Scene loadScene(const std::string& path, const std::vector<ConfigOverride>& overrides) {
  Scene scene;
  loadConfig(path, overrides, scene);
  for (RingConfig& ring : scene.rings) ring.normal_N.normalize();
  return scene;
}

Scene parseScene(const std::string& yaml_text, const std::string& source) {
  Scene scene;
  loadConfigText(yaml_text, source, {}, scene);
  for (RingConfig& ring : scene.rings) ring.normal_N.normalize();
  return scene;
}

}  // namespace coni::geometry
