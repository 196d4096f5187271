#include "coni/geometry/scene.hpp"

#include <cmath>

namespace coni::geometry {

namespace {

// Physical ranges (docs/scene.md): a scene is a vehicle's surroundings, not the planet.
constexpr double kMaxCoordinate_m = 1e4;  // |centre_N_m| per axis
constexpr double kMaxSize_m = 1e3;        // box edges
constexpr double kMaxRotation_rad = 1e3;  // |rotation_N_rad|: more is no physical rotation vector

}  // namespace

void RingConfig::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.field("centre_N_m", centre_N_m, "centre of the opening, in N", Range::within(kMaxCoordinate_m));
  v.field("normal_N", normal_N, "axis through the opening, in N", Range::within(kMaxCoordinate_m));
  v.field("inner_diameter_m", inner_diameter_m, "diameter of the opening", Range::openLow(0.0, 100.0));
  v.field("tube_thickness_m", tube_thickness_m, "diameter of the rim's tube", Range::closed(0.0, 10.0));
  v.field("required", required, "a path that does not pass through it fails the check");
}

// Each ring's and box's rules; their ranges are declared with the fields.
void RingConfig::validate() const {
  if (name.empty()) throw InputError("name: must be given");
  requireField(normal_N.norm() > 1e-9, "normal_N", "a non-zero vector", normal_N.norm());
}

void BoxConfig::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.field("centre_N_m", centre_N_m, "in N", Range::within(kMaxCoordinate_m));
  v.field("size_m", size_m, "full edge lengths along the box's own axes", Range::openLow(0.0, kMaxSize_m));
  v.field("rotation_N_rad", rotation_N_rad, "rotation vector from N's axes to the box's", Range::within(kMaxRotation_rad));
  v.field("landing_target", landing_target, "the pad: contact allowed, a touchdown must be on it (at most one box)");
}

void BoxConfig::validate() const {
  if (name.empty()) throw InputError("name: must be given");
}

void BodyConfig::visit(ConfigVisitor& v) {
  v.field("size_m", size_m, "the quadrotor as a box in B: x, y, z edge lengths", Range::openLow(0.0, 10.0));
}

void Scene::visit(ConfigVisitor& v) {
  v.field("name", name, "");
  v.list("rings", rings, "rings fixed to the target");
  v.list("boxes", boxes, "boxes fixed to the target: the vehicle's body, posts, the pad");
  v.section("body", body, "the quadrotor's body");
  v.field("margin_m", margin_m, "a clearance below this fails the check", Range::closed(0.0, 100.0));
}

// A rule across the boxes; the rest is declared with the fields or in the items' validate().
void Scene::validate() const {
  int landing_targets = 0;
  for (const BoxConfig& b : boxes) landing_targets += b.landing_target;
  requireField(landing_targets <= 1, "boxes[].landing_target", "true on at most one box", landing_targets);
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
