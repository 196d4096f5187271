// The closed loop's per-step collision test (geometry/contact.hpp) against an independent
// truth: CGAL's exact distance between the two boxes (exactBoxClearance, Polytope_distance_d),
// on random boxes from a seeded generator (about one pair in seven overlapping).
#include <gtest/gtest.h>

#include <random>

#include "coni/common/rotation.hpp"
#include "coni/geometry/clearance.hpp"
#include "coni/geometry/contact.hpp"

namespace coni::geometry {
namespace {

TEST(Collision, BoxesOverlapAsCgalsExactDistanceSays) {
  std::mt19937_64 engine(20);
  std::uniform_real_distribution<double> size(0.05, 1.0), offset(-1.0, 1.0), angle(-3.0, 3.0);
  int overlapping = 0, apart = 0, grazing = 0;
  for (int k = 0; k < 1000; ++k) {
    BodyConfig body;
    body.size_m = {size(engine), size(engine), size(engine)};
    BoxConfig box;
    box.size_m = {size(engine), size(engine), size(engine)};
    box.centre_N_m = {offset(engine), offset(engine), offset(engine)};
    box.rotation_N_rad = {angle(engine), angle(engine), angle(engine)};
    const Pose pose{0.0, {offset(engine), offset(engine), offset(engine)},
                    quaternionFromRotationVector({angle(engine), angle(engine), angle(engine)})};
    const double exact = exactBoxClearance(body, pose, box);  // 0 when touching or inside
    // The test's 1e-12 slack on parallel axes may call boxes within about 1e-11 m touching.
    if (exact > 0.0 && exact < 1e-9) {
      ++grazing;
      continue;
    }
    const bool overlap = boxesOverlap(pose.p_N_m, pose.q_NB.toRotationMatrix(), 0.5 * body.size_m, box.centre_N_m,
                                      quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix(), 0.5 * box.size_m);
    EXPECT_EQ(overlap, exact <= 0.0) << "pair " << k << ": exact clearance " << exact;
    (exact <= 0.0 ? overlapping : apart) += 1;
  }
  // Both answers drawn often enough to mean something; grazing pairs are rare.
  EXPECT_GT(overlapping, 100);
  EXPECT_GT(apart, 100);
  EXPECT_LT(grazing, 5);
}

// Face to face along x: touching counts as overlap; 1 um apart does not. Rotated a quarter
// turn about z, the same boxes swap their x and y extents.
TEST(Collision, TouchingFacesOverlapAndAGapDoesNot) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d half_a(0.5, 0.2, 0.1), half_b(0.3, 0.3, 0.3);
  EXPECT_TRUE(boxesOverlap({0, 0, 0}, I, half_a, {0.8, 0, 0}, I, half_b));
  EXPECT_FALSE(boxesOverlap({0, 0, 0}, I, half_a, {0.800001, 0, 0}, I, half_b));
  const Eigen::Matrix3d quarter = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(boxesOverlap({0, 0, 0}, quarter, half_a, {0.5, 0, 0}, I, half_b));     // a's x-extent now 0.2
  EXPECT_FALSE(boxesOverlap({0, 0, 0}, quarter, half_a, {0.500001, 0, 0}, I, half_b));
}

// The scene query: an obstacle is named, the landing target only flagged, a ring's rim named
// where the body's clearance to its tube (ringClearance) is not positive.
TEST(Collision, TheSceneQueryNamesTheObjectTouched) {
  Scene scene;
  BoxConfig post;
  post.name = "post";
  post.centre_N_m = {2.0, 0.0, 0.5};
  BoxConfig pad;
  pad.name = "pad";
  pad.size_m = {0.5, 0.5, 0.02};
  pad.centre_N_m = {0.0, 0.0, -0.01};
  pad.landing_target = true;
  RingConfig ring;
  ring.name = "ring";
  ring.centre_N_m = {-2.0, 0.0, 1.0};
  scene.boxes = {post, pad};
  scene.rings = {ring};
  const SceneContact contact(&scene);
  ASSERT_NE(contact.landingTarget(), nullptr);
  EXPECT_EQ(contact.landingTarget()->name, "pad");
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();
  const SceneContact::Touch clear = contact.touched({0.0, 0.0, 1.0}, level);
  EXPECT_EQ(clear.object, nullptr);
  EXPECT_FALSE(clear.on_landing_target);
  const SceneContact::Touch on_pad = contact.touched({0.0, 0.0, 0.04}, level);  // the body's half height 0.04
  EXPECT_EQ(on_pad.object, nullptr);
  EXPECT_TRUE(on_pad.on_landing_target);
  const SceneContact::Touch at_post = contact.touched({1.45, 0.0, 0.5}, level);  // 0.5 + 0.1020 reaches past 1.5
  ASSERT_NE(at_post.object, nullptr);
  EXPECT_EQ(*at_post.object, "post");
  EXPECT_EQ(contact.touched({1.35, 0.0, 0.5}, level).object, nullptr);
  for (const double y : {0.0, 0.1, 0.12, 0.2}) {  // the rim's inside is at 0.21
    const SceneContact::Touch t = contact.touched({-2.0, y, 1.0}, level);
    EXPECT_EQ(t.object != nullptr, ringClearance(scene.body, Pose{0.0, {-2.0, y, 1.0}, level}, ring) <= 0.0) << y;
  }
  ASSERT_NE(contact.touched({-2.0, 0.2, 1.0}, level).object, nullptr);
  EXPECT_EQ(contact.touched({-2.0, 0.0, 1.0}, level).object, nullptr);
  EXPECT_EQ(SceneContact(nullptr).touched({0, 0, 0}, level).object, nullptr);
}

}  // namespace
}  // namespace coni::geometry
