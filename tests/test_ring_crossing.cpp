// The paper's ring-crossing task end to end: the figure-8 reference clears the four rings of
// trajectories/rings.yaml, and CoNi-MPC flying it over a target on an S-curve at the paper's
// speeds (mean 0.15 m/s, max 0.38 m/s) threads every ring without contact.
#include <gtest/gtest.h>

#include <set>

#include "coni/geometry/clearance.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni {
namespace {

const std::string kDir = std::string(CONI_SOURCE_DIR) + "/trajectories/";

const Reference& figure8() {
  static const Reference reference = trajectories::author(trajectories::loadSpec(kDir + "figure8.yaml", {}), "figure8").reference;
  return reference;
}

TEST(RingCrossing, TheFigure8ReferenceClearsEveryRingByTheMargin) {
  const geometry::Scene scene = geometry::loadScene(kDir + "rings.yaml");
  ASSERT_EQ(scene.rings.size(), 4u);
  std::vector<geometry::Pose> poses;
  for (const auto& s : figure8().samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
  const geometry::ClearanceReport report = geometry::checkClearance(scene, poses);
  for (const auto& ring : report.rings) {
    ASSERT_EQ(ring.passes.size(), 1u) << ring.name;  // one lap, each ring once
    EXPECT_GE(ring.passes[0].clearance_m, 0.05) << ring.name;
  }
  EXPECT_TRUE(report.contacts.empty());
  EXPECT_GE(report.min_clearance_m, 0.05);
}

TEST(RingCrossing, ClosedLoopOverAnSCurveAtThePapersSpeedsThreadsEveryRing) {
  sim::SimulatorConfig config;
  config.motion.type = "s-curve";
  config.motion.speed_mps = 0.15;
  config.motion.s_curve.speed_amplitude_mps = 0.19;
  config.motion.s_curve.speed_second_harmonic_mps = 0.04;
  sim::FlightOptions options;
  options.duration_s = figure8().duration_s;  // one lap: the test stays short
  const sim::FlightResult flight = sim::flyPaperLoop(config, mpc::FixedPlanWindow(figure8()), options);
  const geometry::Scene scene = geometry::loadScene(kDir + "rings.yaml");
  std::vector<geometry::Pose> poses;
  for (const auto& row : flight.log) poses.push_back({row.t_s, row.truth.p_N_m, row.truth.q_NB});
  const geometry::ClearanceReport report = geometry::checkClearance(scene, poses);
  for (const auto& ring : report.rings) {
    ASSERT_EQ(ring.passes.size(), 1u) << ring.name;
    EXPECT_GT(ring.passes[0].clearance_m, 0.0) << ring.name;
  }
  EXPECT_TRUE(report.contacts.empty());
  EXPECT_GT(report.min_clearance_m, 0.03);  // these seeds give 65 mm; contact is far
}

TEST(RingCrossing, TheSCurveRunsAtThePapersSpeeds) {
  sim::MotionConfig config;
  config.type = "s-curve";
  config.speed_mps = 0.15;
  config.s_curve.speed_amplitude_mps = 0.19;
  config.s_curve.speed_second_harmonic_mps = 0.04;
  const sim::TargetMotion motion(config, 1);
  double sum = 0.0, highest = 0.0, lowest = 1e9;
  int n = 0;
  for (double t = config.ramp_s; t < config.ramp_s + 10.0 * config.s_curve.speed_period_s; t += 0.01, ++n) {
    const double speed = motion.at(t).velocity_W_mps.norm();
    sum += speed;
    highest = std::max(highest, speed);
    lowest = std::min(lowest, speed);
  }
  EXPECT_NEAR(sum / n, 0.15, 1e-3);
  EXPECT_NEAR(highest, 0.38, 1e-4);
  EXPECT_GE(lowest, 0.0);
}

}  // namespace
}  // namespace coni
