// Clearance with geometry computable by hand: a box through a ring centred, offset, tilted,
// grazing and missing; a box beside a box; a path through a ring. The ring of the paper:
// 420 mm opening, a 20 mm tube; the body 203.9 x 197.5 x 80 mm.
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/rotation.hpp"
#include "coni/geometry/clearance.hpp"

namespace coni::geometry {
namespace {

RingConfig ring() {
  RingConfig r;
  r.name = "ring";
  r.normal_N = Eigen::Vector3d::UnitX();
  return r;
}

Pose at(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity(), double t = 0.0) {
  return {t, p, q};
}

// In the ring's plane the body's cross-section is the y-z rectangle of half sizes a, b; its
// clearance to the opening of radius 0.21 is 0.21 minus its farthest corner's radius.
const double a = 0.1975 / 2, b = 0.08 / 2;

TEST(Geometry, BoxCentredInARing) {
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, 0, 0}), ring()), 0.21 - std::hypot(a, b), 1e-9);
}

TEST(Geometry, BoxOffsetInARing) {
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, 0.05, 0}), ring()), 0.21 - std::hypot(a + 0.05, b), 1e-9);
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, -0.03, 0.06}), ring()), 0.21 - std::hypot(a + 0.03, b + 0.06), 1e-9);
}

TEST(Geometry, ARotatedRingAndBodyKeepTheirClearance) {
  // Turn the whole scene by one rotation: the clearance cannot change. And roll about the
  // ring's axis turns the rectangle in the plane: its farthest corner stays as far.
  const Eigen::Quaterniond turn = quaternionFromRotationVector({0.4, -0.7, 1.1});
  RingConfig tilted = ring();
  tilted.centre_N_m = turn * Eigen::Vector3d(0.0, 0.05, 0.0);
  tilted.normal_N = turn * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, 0, 0}, turn), tilted), 0.21 - std::hypot(a + 0.05, b), 1e-9);
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, 0, 0}, quaternionFromRotationVector({0.9, 0, 0})), ring()),
              0.21 - std::hypot(a, b), 1e-9);
}

TEST(Geometry, BoxGrazingTheRim) {
  const double offset = std::sqrt(0.21 * 0.21 - b * b) - a;  // the far corner on the rim
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({0, offset, 0}), ring()), 0.0, 1e-9);
  EXPECT_LT(ringClearance(BodyConfig{}, at({0, offset + 0.005, 0}), ring()), 0.0);  // into the tube
}

TEST(Geometry, BoxMissingTheRing) {
  // 2 m along the axis: the nearest points are the rectangle's corner and the rim beside it.
  const double along = 2.0 - 0.2039 / 2;
  EXPECT_NEAR(ringClearance(BodyConfig{}, at({2.0, 0, 0}), ring()), std::hypot(along, 0.22 - std::hypot(a, b)) - 0.01, 1e-9);
}

TEST(Geometry, BoxBesideABox) {
  BoxConfig box;
  box.name = "box";
  box.size_m = {0.5, 0.5, 0.5};
  box.centre_N_m = {1.0, 0.0, 0.0};
  EXPECT_NEAR(boxClearance(BodyConfig{}, at({0, 0, 0}), box), 1.0 - 0.25 - 0.2039 / 2, 1e-9);
  box.centre_N_m = {1.0, 1.0, 0.1};
  EXPECT_NEAR(boxClearance(BodyConfig{}, at({0, 0, 0}), box), std::hypot(0.75 - 0.2039 / 2, 0.75 - a), 1e-9);
  // A box turned by 45 degrees about z presents an edge: half diagonal 0.25 sqrt(2).
  box.centre_N_m = {1.0, 0.0, 0.0};
  box.rotation_N_rad = {0.0, 0.0, M_PI / 4};
  EXPECT_NEAR(boxClearance(BodyConfig{}, at({0, 0, 0}), box), 1.0 - 0.25 * std::sqrt(2.0) - 0.2039 / 2, 1e-9);
  box.centre_N_m = {0.2, 0.0, 0.0};  // overlapping
  EXPECT_EQ(boxClearance(BodyConfig{}, at({0, 0, 0}), box), 0.0);
}

TEST(Geometry, APathThroughARingIsOnePassWithTheCentredClearance) {
  Scene scene;
  scene.rings = {ring()};
  std::vector<Pose> path;
  for (int k = 0; k <= 20; ++k) path.push_back(at({-1.0 + 0.1 * k, 0.0, 0.0}, Eigen::Quaterniond::Identity(), 0.05 * k));
  const ClearanceReport report = checkClearance(scene, path);
  ASSERT_EQ(report.rings.size(), 1u);
  ASSERT_EQ(report.rings[0].passes.size(), 1u);
  EXPECT_NEAR(report.rings[0].passes[0].time_s, 0.5, 1e-12);
  EXPECT_NEAR(report.rings[0].passes[0].clearance_m, 0.21 - std::hypot(a, b), 1e-9);
  EXPECT_TRUE(report.contacts.empty());
}

TEST(Geometry, TheContinuousMinimumIsFoundBetweenSamples) {
  // Two poses either side of a box's corner: at each the clearance is large, between them
  // the body passes 1 cm from it. Sampled only at the ends, the check must still see it.
  Scene scene;
  BoxConfig post;
  post.name = "post";
  post.size_m = {0.1, 0.1, 2.0};
  post.centre_N_m = {0.0, 0.05 + a + 0.01, 0.0};  // its near face 1 cm beside the body's side at x = 0
  scene.boxes = {post};
  const std::vector<Pose> path = {at({-3.0, 0, 0}, Eigen::Quaterniond::Identity(), 0.0),
                                  at({3.0, 0, 0}, Eigen::Quaterniond::Identity(), 1.0)};
  ClearanceOptions options;
  options.tolerance_m = 1e-4;
  const ClearanceReport report = checkClearance(scene, path, options);
  EXPECT_NEAR(report.boxes[0].min_clearance_m, 0.01, 1e-4);  // the stated tolerance
  EXPECT_NEAR(report.boxes[0].time_s, 0.5, 0.05);
}

TEST(Geometry, APathBesideTheRingMissesIt) {
  Scene scene;
  scene.rings = {ring()};
  std::vector<Pose> path;
  for (int k = 0; k <= 20; ++k) path.push_back(at({-1.0 + 0.1 * k, 0.5, 0.0}, Eigen::Quaterniond::Identity(), 0.05 * k));
  const ClearanceReport report = checkClearance(scene, path);
  EXPECT_TRUE(report.rings[0].passes.empty());
  EXPECT_GT(report.rings[0].min_clearance_m, 0.1);
}

}  // namespace
}  // namespace coni::geometry
