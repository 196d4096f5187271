// Flatness: the thrust reproduces the acceleration, the body rates integrate to the
// attitude, and the yaw is the one asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/flatness/flatness.hpp"
#include "coni/minco/minco.hpp"

namespace coni::flatness {
namespace {

// Moving at both ends: a heading along the velocity is smooth only away from rest.
minco::Trajectory sampleTrajectory() {
  minco::BoundaryState head, tail;
  head.position = {-4.0, 0.0, 2.0};
  head.velocity = {0.8, 0.3, 0.0};
  tail.velocity = {0.4, -0.3, 0.0};
  tail.position = {0.0, 0.0, 0.0};
  Eigen::Matrix3Xd waypoints(3, 3);
  waypoints << -3.0, -1.0, 0.5, 1.0, -1.0, 0.5, 2.5, 1.5, 0.8;
  minco::MinimumJerk minco;
  minco.solve(head, tail, waypoints, Eigen::Vector4d(1.5, 2.0, 1.8, 1.6));
  return minco.trajectory();
}

FlatState stateAt(const minco::Trajectory& trajectory, const YawSpec& yaw_spec, double t, double& yaw) {
  FlatOutput flat;
  flat.position = trajectory.evaluate(t, 0);
  flat.velocity = trajectory.evaluate(t, 1);
  flat.acceleration = trajectory.evaluate(t, 2);
  flat.jerk = trajectory.evaluate(t, 3);
  yawFor(yaw_spec, flat, yaw, flat.yaw_rad, flat.yaw_rate_radps);
  yaw = flat.yaw_rad;
  return flatToState(flat, t);
}

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));  // ZYX yaw
}

double angleDifference(double a, double b) { return std::remainder(a - b, 2.0 * std::numbers::pi); }

class EveryYawMode : public ::testing::TestWithParam<int> {};

YawSpec yawSpecOf(int mode) {
  YawSpec spec;
  spec.mode = static_cast<YawMode>(mode);
  spec.constant_rad = 0.7;
  spec.point_N_m = {1.0, 2.0, 0.0};
  return spec;
}

TEST_P(EveryYawMode, ThrustAlongBodyZReproducesTheAcceleration) {
  const minco::Trajectory trajectory = sampleTrajectory();
  double yaw = 0.0;
  for (double t = 0.0; t <= trajectory.duration(); t += 0.05) {
    const FlatState state = stateAt(trajectory, yawSpecOf(GetParam()), t, yaw);
    const Eigen::Vector3d expected = trajectory.evaluate(t, 2) - gravity_W();
    EXPECT_LT((state.q_NB * Eigen::Vector3d(0.0, 0.0, state.thrust_mps2) - expected).norm(), 1e-12) << t;
  }
}

TEST_P(EveryYawMode, IntegratedBodyRatesReproduceTheAttitude) {
  // RK4 on q_dot = 1/2 q (x) (0, w(t)) with w from flatness at the stage times; 1 ms steps
  // leave O(h^4) ~ 1e-12 per unit time: 1e-8 rad over the whole trajectory is strict.
  const minco::Trajectory trajectory = sampleTrajectory();
  const YawSpec spec = yawSpecOf(GetParam());
  double yaw = 0.0, yaw_probe = 0.0;
  Eigen::Vector4d q = toWxyz(stateAt(trajectory, spec, 0.0, yaw).q_NB);
  auto q_dot = [&](const Eigen::Vector4d& quaternion, double t) {
    yaw_probe = yaw;
    const Eigen::Vector3d w = stateAt(trajectory, spec, t, yaw_probe).rate_B_radps;
    return Eigen::Vector4d(0.5 * quaternionRightMatrix(Eigen::Vector4d(0.0, w.x(), w.y(), w.z())) * quaternion);
  };
  const double h = 1e-3;
  double worst = 0.0;
  for (int k = 0; (k + 1) * h <= trajectory.duration(); ++k) {
    const double t = k * h;
    const Eigen::Vector4d k1 = q_dot(q, t), k2 = q_dot(q + 0.5 * h * k1, t + 0.5 * h),
                          k3 = q_dot(q + 0.5 * h * k2, t + 0.5 * h), k4 = q_dot(q + h * k3, t + h);
    q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    const FlatState state = stateAt(trajectory, spec, t + h, yaw);
    worst = std::max(worst, rotationAngleBetween(fromWxyz(q).normalized(), state.q_NB));
  }
  EXPECT_LT(worst, 1e-8);
}

TEST_P(EveryYawMode, TheYawIsTheOneAskedFor) {
  const minco::Trajectory trajectory = sampleTrajectory();
  const YawSpec spec = yawSpecOf(GetParam());
  double yaw = 0.0;
  for (double t = 0.0; t <= trajectory.duration(); t += 0.1) {
    const FlatState state = stateAt(trajectory, spec, t, yaw);
    const Eigen::Vector3d p = trajectory.evaluate(t, 0), v = trajectory.evaluate(t, 1);
    double expected = spec.constant_rad;
    if (spec.mode == YawMode::kVelocity) {
      if (v.head<2>().norm() < 1e-6) continue;
      expected = std::atan2(v.y(), v.x());
    }
    if (spec.mode == YawMode::kFacePoint) expected = std::atan2(spec.point_N_m.y() - p.y(), spec.point_N_m.x() - p.x());
    EXPECT_LT(std::abs(angleDifference(yawOf(state.q_NB), expected)), 1e-12) << t;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, EveryYawMode, ::testing::Values(0, 1, 2));

TEST(Flatness, BodyRatesAgreeWithDifferencesOfTheAttitude) {
  const minco::Trajectory trajectory = sampleTrajectory();
  const YawSpec spec = yawSpecOf(1);
  const double h = 1e-5;
  for (double t : {0.7, 2.1, 4.4, 6.0}) {
    double yaw = 0.0;
    stateAt(trajectory, spec, t - 0.01, yaw);
    double y0 = yaw, y1 = yaw, y2 = yaw;
    const FlatState now = stateAt(trajectory, spec, t, y0), plus = stateAt(trajectory, spec, t + h, y1),
                    minus = stateAt(trajectory, spec, t - h, y2);
    // w = 2 vec(q^-1 q_dot), q_dot by central differences: O(h^2) ~ 1e-10.
    Eigen::Quaterniond q_dot;
    q_dot.coeffs() = (plus.q_NB.coeffs() * (plus.q_NB.coeffs().dot(now.q_NB.coeffs()) < 0 ? -1.0 : 1.0) -
                      minus.q_NB.coeffs() * (minus.q_NB.coeffs().dot(now.q_NB.coeffs()) < 0 ? -1.0 : 1.0)) / (2 * h);
    const Eigen::Vector3d w = 2.0 * (now.q_NB.conjugate() * q_dot).vec();
    EXPECT_LT((w - now.rate_B_radps).norm(), 1e-6) << t;
  }
}

TEST(Flatness, AlongTheVelocityFromRestTheYawIsTheDepartureHeading) {
  minco::BoundaryState head, tail;
  tail.position = {1.0, 2.0, 0.5};
  minco::MinimumJerk minco;
  minco.solve(head, tail, Eigen::Matrix3Xd(3, 0), Eigen::VectorXd::Constant(1, 3.0));
  const minco::Trajectory trajectory = minco.trajectory();
  YawSpec spec;
  spec.mode = YawMode::kVelocity;
  double yaw = -1.0;
  stateAt(trajectory, spec, 0.0, yaw);
  EXPECT_NEAR(yaw, std::atan2(2.0, 1.0), 1e-12);  // a straight line: its heading from the first instant
}

TEST(Flatness, HoverIsLevelAtGravityThrust) {
  FlatOutput hover;
  hover.yaw_rad = 0.3;
  const FlatState state = flatToState(hover, 0.0);
  EXPECT_NEAR(state.thrust_mps2, kGravity_mps2, 1e-15);
  EXPECT_LT(rotationAngleBetween(state.q_NB, quaternionFromYawPitchRoll(0.3, 0.0, 0.0)), 1e-15);
  EXPECT_LT(state.rate_B_radps.norm(), 1e-15);
}

TEST(Flatness, FreeFallIsAnErrorNamingTheTime) {
  FlatOutput falling;
  falling.acceleration = {0.0, 0.0, -9.7};
  try {
    flatToState(falling, 3.25);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("at t = 3.250 s"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace coni::flatness
