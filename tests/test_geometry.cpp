// Clearance with geometry computable by hand: a box through a ring centred, offset, tilted,
// grazing and missing; a box beside a box; a path through a ring. The ring of the paper:
// 420 mm opening, a 20 mm tube; the body 203.9 x 197.5 x 80 mm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "coni/common/rotation.hpp"
#include "coni/geometry/clearance.hpp"
#include "reference/plain_ring_clearance.hpp"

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

// The landing scene of docs/scene.md: the vehicle (its top at z = 0), the 10 mm pad on it
// (the landing target), a post beside; the margin 0.05 m. The body's bottom is 0.04 m below
// its centre, so it touches the pad's top (z = 0.01) with its centre below z = 0.05.
Scene landingScene() {
  Scene scene;
  BoxConfig vehicle, pad, post;
  vehicle.name = "vehicle";
  vehicle.centre_N_m = {0.0, 0.0, -0.2};
  vehicle.size_m = {1.0, 0.7, 0.4};
  pad.name = "pad";
  pad.centre_N_m = {0.0, 0.0, 0.005};
  pad.size_m = {0.5, 0.5, 0.01};
  pad.landing_target = true;
  post.name = "post";
  post.centre_N_m = {1.3, 0.0, 0.5};
  post.size_m = {0.03, 0.03, 1.0};
  scene.boxes = {vehicle, pad, post};
  return scene;
}

// Straight down at (x, 0) from z = 1.005 to z_end in 1 cm steps, 0.01 s apart, from t0 (the
// half centimetre keeps every pose off the pad's top, where contact begins: z = 0.05).
std::vector<Pose> descent(double x, double z_end, double t0 = 0.0) {
  std::vector<Pose> path;
  for (int k = 0; 1.005 - 0.01 * k >= z_end; ++k)
    path.push_back(at({x, 0.0, 1.005 - 0.01 * k}, Eigen::Quaterniond::Identity(), t0 + 0.01 * k));
  return path;
}

ClearanceReport landingReport(const std::vector<Pose>& path, bool landing = true) {
  ClearanceOptions options;
  options.landing = landing;
  return checkClearance(landingScene(), path, options);
}

bool names(const std::vector<std::string>& failures, const std::string& text) {
  for (const std::string& failure : failures)
    if (failure.find(text) != std::string::npos) return true;
  return false;
}

TEST(Landing, ADescentOntoThePadIsATouchdownNotAContact) {
  // A reference's end: down to the pad's centre, its last samples sunk into the pad and the
  // vehicle. Judged up to its touchdown (z = 0.045, the first pose touching the pad), nothing fails.
  const ClearanceReport report = landingReport(descent(0.0, 0.0));
  ASSERT_TRUE(report.touchdown.reached);
  EXPECT_EQ(report.touchdown.object, "pad");
  EXPECT_NEAR(report.touchdown.time_s, 0.96, 1e-9);           // z = 0.045
  EXPECT_NEAR(report.touchdown.approach_time_s, 0.91, 1e-9);  // z = 0.095: the first pose within the margin of the pad
  EXPECT_TRUE(report.contacts.empty());
  // The vehicle under the pad comes within the pad's thickness: not asked the margin on the approach.
  EXPECT_NEAR(report.boxes[0].min_clearance_m, 0.005, 1e-3);
  EXPECT_GE(report.boxes[0].margin_clearance_m, 0.05);
  EXPECT_TRUE(clearanceFailures(landingScene(), report).empty()) << clearanceFailures(landingScene(), report).front();
}

TEST(Landing, TheSameDescentFailsWhereThePathMayNotLand) {
  // A fixed point (or a periodic reference) that comes down on the pad touched it.
  const ClearanceReport report = landingReport(descent(0.0, 0.0), false);
  EXPECT_FALSE(report.touchdown.allowed);
  EXPECT_FALSE(report.touchdown.reached);
  const auto failures = clearanceFailures(landingScene(), report);
  EXPECT_TRUE(names(failures, "contact with pad")) << failures.size();
  EXPECT_TRUE(names(failures, "not a touchdown (the path does not land)"));
  EXPECT_TRUE(names(failures, "contact with vehicle"));  // the sunk samples were judged too
}

TEST(Landing, TouchingThePadAndLeavingItIsAContact) {
  // Down to the pad, then up again: the path does not end on it.
  std::vector<Pose> path = descent(0.0, 0.04);
  const std::vector<Pose> down = path;
  for (auto it = down.rbegin() + 1; it != down.rend(); ++it) path.push_back(at(it->p_N_m, it->q_NB, path.back().t_s + 0.01));
  const ClearanceReport report = landingReport(path);
  EXPECT_TRUE(report.touchdown.allowed);
  EXPECT_FALSE(report.touchdown.reached);
  EXPECT_TRUE(names(clearanceFailures(landingScene(), report), "contact with pad"));
  EXPECT_TRUE(names(clearanceFailures(landingScene(), report), "not a touchdown (the path does not end on it)"));
}

TEST(Landing, TouchingThePadBeforeTheTouchdownIsAContact) {
  // A bounce: down to the pad, up 20 cm, and down to land.
  std::vector<Pose> path = descent(0.0, 0.04);
  for (int k = 1; k <= 20; ++k) path.push_back(at({0.0, 0.0, 0.045 + 0.01 * k}, Eigen::Quaterniond::Identity(), path.back().t_s + 0.01));
  for (int k = 1; k <= 20; ++k) path.push_back(at({0.0, 0.0, 0.245 - 0.01 * k}, Eigen::Quaterniond::Identity(), path.back().t_s + 0.01));
  const ClearanceReport report = landingReport(path);
  ASSERT_TRUE(report.touchdown.reached);
  EXPECT_NEAR(report.touchdown.time_s, path.back().t_s, 1e-9);
  ASSERT_EQ(report.contacts.size(), 1u);
  EXPECT_EQ(report.contacts[0].object, "pad");
  EXPECT_NEAR(report.contacts[0].time_s, 0.96, 0.011);  // the first touch, at z = 0.05 to 0.045
  EXPECT_TRUE(names(clearanceFailures(landingScene(), report), "before the touchdown on pad at t = "));
}

TEST(Landing, TouchingTheVehicleStillFails) {
  // Down beside the pad onto the vehicle's top: no touchdown on the target, a contact.
  const ClearanceReport report = landingReport(descent(0.4, 0.0));
  EXPECT_FALSE(report.touchdown.reached);
  const auto failures = clearanceFailures(landingScene(), report);
  EXPECT_TRUE(names(failures, "contact with vehicle"));
  EXPECT_FALSE(names(failures, "contact with pad"));
}

TEST(Landing, TheMarginHoldsBeforeTheFinalApproach) {
  // Past the post 3 cm from its face, then down onto the pad: the post's margin still fails.
  std::vector<Pose> path;
  const double x = 1.3 - 0.015 - 0.2039 / 2 - 0.03;
  for (int k = 0; k <= 20; ++k) path.push_back(at({x * k / 20.0, 0.0, 1.0}, Eigen::Quaterniond::Identity(), 0.01 * k));
  std::reverse(path.begin(), path.end());
  for (int k = 0; k <= 20; ++k) path[k].t_s = 0.01 * k;
  for (const Pose& pose : descent(0.0, 0.0, 0.21)) path.push_back(pose);
  const ClearanceReport report = landingReport(path);
  ASSERT_TRUE(report.touchdown.reached);
  const auto failures = clearanceFailures(landingScene(), report);
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_TRUE(names(failures, "post: clearance ")) << failures[0];
  EXPECT_NEAR(report.boxes[2].margin_clearance_m, 0.03, 1e-3);
}

// The double-precision box distance (vertex-box and edge-edge pairs, used where the
// separating-axis bound proves the boxes at least 1 um apart) against CGAL's exact one, on
// random pairs from far apart to nearly touching, and through CGAL's range near contact.
TEST(Geometry, TheFastBoxDistanceEqualsCgalsExactOne) {
  std::mt19937_64 engine(91);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0), size(0.05, 1.5);
  int compared = 0, near = 0;
  for (int trial = 0; trial < 400; ++trial) {
    BodyConfig body;
    body.size_m = {size(engine), size(engine), size(engine)};
    BoxConfig box;
    box.name = "box";
    box.size_m = {size(engine), size(engine), size(engine)};
    box.rotation_N_rad = {3.0 * uniform(engine), 3.0 * uniform(engine), 3.0 * uniform(engine)};
    const Eigen::Vector3d direction = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)).normalized();
    // From 3 m apart down to the boxes' own scale, where edges and faces come close.
    const double distance = trial % 4 == 0 ? 3.0 * std::abs(uniform(engine)) : 0.3 + 0.6 * std::abs(uniform(engine));
    box.centre_N_m = Eigen::Vector3d(0.1, -0.2, 1.0) + distance * direction;
    const Pose pose = at({0.1, -0.2, 1.0}, quaternionFromRotationVector({3.0 * uniform(engine), 3.0 * uniform(engine), 3.0 * uniform(engine)}));
    const double fast = boxClearance(body, pose, box), exact = exactBoxClearance(body, pose, box);
    EXPECT_NEAR(fast, exact, 1e-9) << trial;
    ++compared;
    near += exact > 0.0 && exact < 0.05;
  }
  EXPECT_EQ(compared, 400);
  EXPECT_GT(near, 5);  // some pairs nearly touch
  // Parallel faces 2 um apart (the fast path), and 0.5 um apart (CGAL's, below 1 um).
  BoxConfig slab;
  slab.name = "slab";
  slab.size_m = {0.5, 0.5, 0.5};
  for (double gap : {2e-6, 5e-7}) {
    slab.centre_N_m = {0.25 + 0.2039 / 2 + gap, 0.01, 0.0};
    EXPECT_NEAR(boxClearance(BodyConfig{}, at({0, 0, 0}), slab), gap, 1e-12);
  }
}

// The rim distance (a coarse-to-fine scan, then Newton on the squared distance's derivative
// from each scan minimum) against the plain one it replaced (every angle of the spans that
// may hold the minimum, golden section to 1e-10 rad per metre) and against a dense scan of
// 2^14 angles, on random rings, bodies and poses: centred, offset, grazing, cutting the tube
// and far. Both refinements converge on the same minimum to round-off (1e-10 m, the
// refinement's stated accuracy); no dense sample lies below the fast value, and the fast value
// lies above the dense scan's least less its radius-Lipschitz gap (half a step of arc), the
// true minimum's lower bound.
TEST(Geometry, TheFastRimDistanceEqualsThePlainOneAndADenseScan) {
  std::mt19937_64 engine(17);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0), unit(0.0, 1.0);
  constexpr int kDense = 1 << 14;
  int negative = 0, grazing = 0;
  double worst_plain = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    BodyConfig body;
    body.size_m = {0.05 + 0.4 * unit(engine), 0.05 + 0.4 * unit(engine), 0.02 + 0.2 * unit(engine)};
    RingConfig rim;
    rim.name = "ring";
    rim.inner_diameter_m = 0.2 + 1.5 * unit(engine);
    rim.tube_thickness_m = 0.005 + 0.05 * unit(engine);
    rim.centre_N_m = {uniform(engine), uniform(engine), 1.0 + uniform(engine)};
    rim.normal_N = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)).normalized();
    const double radius = 0.5 * (rim.inner_diameter_m + rim.tube_thickness_m);
    // Within the ring's reach: from its centre out to past its rim, up to a body size off its plane.
    const Eigen::Vector3d offset = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)) * (trial % 5 == 0 ? 3.0 : 1.2) * radius;
    const Pose pose = at(rim.centre_N_m + offset, quaternionFromRotationVector({3.0 * uniform(engine), 3.0 * uniform(engine), 3.0 * uniform(engine)}));
    const double fast = ringClearance(body, pose, rim), plain = plain::ringClearance(body, pose, rim);
    EXPECT_NEAR(fast, plain, 1e-10) << trial;
    worst_plain = std::max(worst_plain, std::abs(fast - plain));
    // The dense scan, in N: the rim's centre line through an orthonormal pair of its plane.
    const Eigen::Vector3d u = rim.normal_N.unitOrthogonal(), w = rim.normal_N.cross(u);
    double dense = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kDense; ++k) {
      const double angle = 2.0 * M_PI * k / kDense;
      const Eigen::Vector3d point = rim.centre_N_m + radius * (std::cos(angle) * u + std::sin(angle) * w);
      const Eigen::Vector3d local = pose.q_NB.conjugate() * (point - pose.p_N_m);
      dense = std::min(dense, (local.cwiseAbs() - 0.5 * body.size_m).cwiseMax(0.0).norm());
    }
    dense -= 0.5 * rim.tube_thickness_m;
    EXPECT_LE(fast, dense + 1e-12) << trial;
    EXPECT_GE(fast, dense - radius * M_PI / kDense - 1e-12) << trial;
    negative += fast < -0.5 * rim.tube_thickness_m + 1e-12;  // the rim's centre line cuts the body
    grazing += fast > -0.5 * rim.tube_thickness_m + 1e-12 && fast < 0.02;
  }
  EXPECT_GT(negative, 5);
  EXPECT_GT(grazing, 5);
  RecordProperty("worst_difference_to_plain_m", std::to_string(worst_plain));
}

TEST(Geometry, AScenesNonPhysicalValuesAreRefused) {
  auto refused = [](auto change) {
    Scene scene;
    scene.rings = {ring()};
    BoxConfig box;
    box.name = "box";
    scene.boxes = {box};
    change(scene);
    try {
      validateConfig(scene);
    } catch (const InputError&) {
      return true;
    }
    return false;
  };
  EXPECT_FALSE(refused([](Scene&) {}));
  // A rotation vector of 1e155 rad once crashed CGAL (SIGFPE in Gmpzf); 1e3 rad is the limit.
  EXPECT_TRUE(refused([](Scene& s) { s.boxes[0].rotation_N_rad.x() = 1e155; }));
  EXPECT_TRUE(refused([](Scene& s) { s.boxes[0].rotation_N_rad.z() = -2e3; }));
  EXPECT_FALSE(refused([](Scene& s) { s.boxes[0].rotation_N_rad.z() = 900.0; }));
  // Ring values of 1e308 once made a clearance null or changed a normal silently.
  EXPECT_TRUE(refused([](Scene& s) { s.rings[0].centre_N_m.y() = 1e308; }));
  EXPECT_TRUE(refused([](Scene& s) { s.rings[0].normal_N = {1e308, 1e308, 0.0}; }));
  EXPECT_TRUE(refused([](Scene& s) { s.rings[0].inner_diameter_m = 1e308; }));
  EXPECT_TRUE(refused([](Scene& s) { s.rings[0].tube_thickness_m = std::nan(""); }));
  EXPECT_TRUE(refused([](Scene& s) { s.boxes[0].centre_N_m.x() = 2e4; }));
  EXPECT_TRUE(refused([](Scene& s) { s.boxes[0].size_m.x() = 1e308; }));
  EXPECT_TRUE(refused([](Scene& s) { s.margin_m = 1e308; }));
}

TEST(Geometry, APoseFarFromTheTargetIsRefusedNotSearched) {
  // A reference row teleported to 1e308 m once made the interval search grow without end.
  Scene scene;
  scene.rings = {ring()};
  std::vector<Pose> path = {at({-1, 0, 0}, Eigen::Quaterniond::Identity(), 0.0), at({1e308, 0, 0}, Eigen::Quaterniond::Identity(), 0.1),
                            at({1, 0, 0}, Eigen::Quaterniond::Identity(), 0.2)};
  EXPECT_THROW(checkClearance(scene, path), InputError);
  path[1].p_N_m.x() = std::nan("");
  EXPECT_THROW(checkClearance(scene, path), InputError);
  // The message (built only for a refused pose) names the pose and the field.
  path[1].p_N_m.x() = 0.0;
  path[1].q_NB.coeffs() *= 1.1;
  try {
    checkClearance(scene, path);
    ADD_FAILURE() << "a non-unit quaternion was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose 1 (t_s 0.1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("q_NB"), std::string::npos) << e.what();
  }
  path[1].q_NB = Eigen::Quaterniond::Identity();
  path[1].t_s = std::nan("");
  EXPECT_THROW(checkClearance(scene, path), InputError);
}

}  // namespace
}  // namespace coni::geometry
