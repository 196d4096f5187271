// Flatness: the thrust reproduces the acceleration, the body rates integrate to the
// attitude, the yaw is the one asked for with the derivatives it has, and the yaw-free map
// the planner constrains (thrust, tilt rate) equals the full map's and has the gradients it
// claims.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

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
  const YawDemand demand = yawDemand(yaw_spec, flat);
  flat.yaw_rad = demand.defined ? demand.yaw_rad : yaw;
  flat.yaw_rate_radps = demand.defined ? demand.rate_radps : 0.0;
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

TEST_P(EveryYawMode, TheDemandsRateAndAccelerationAreItsTimeDerivatives) {
  // Central differences of the demanded yaw (unwrapped over the step) and of its rate:
  // O(h^2) with h = 1e-5 s on rates of order 1, so 1e-6 is strict.
  const minco::Trajectory trajectory = sampleTrajectory();
  const YawSpec spec = yawSpecOf(GetParam());
  auto demandAt = [&](double t) {
    FlatOutput flat;
    flat.position = trajectory.evaluate(t, 0);
    flat.velocity = trajectory.evaluate(t, 1);
    flat.acceleration = trajectory.evaluate(t, 2);
    flat.jerk = trajectory.evaluate(t, 3);
    return yawDemand(spec, flat);
  };
  const double h = 1e-5;
  for (double t = 0.3; t < trajectory.duration() - 0.3; t += 0.37) {
    const YawDemand now = demandAt(t), plus = demandAt(t + h), minus = demandAt(t - h);
    ASSERT_TRUE(now.defined && plus.defined && minus.defined) << t;
    const double rate = angleDifference(plus.yaw_rad, minus.yaw_rad) / (2 * h);
    const double accel = (plus.rate_radps - minus.rate_radps) / (2 * h);
    EXPECT_NEAR(now.rate_radps, rate, 1e-6 * (1.0 + std::abs(rate))) << t;
    EXPECT_NEAR(now.accel_radps2, accel, 1e-5 * (1.0 + std::abs(accel))) << t;
  }
}

TEST(Flatness, TheTiltRateIsTheRollPitchRateForEveryYaw) {
  // |z_B'|^2 = wx^2 + wy^2 whatever the yaw and its rate, and T^2 = |a - g|^2: the map the
  // planner constrains is the full map's, at random flat outputs.
  std::mt19937_64 engine(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    FlatOutput flat;
    flat.acceleration = 6.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    flat.jerk = 10.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    flat.yaw_rad = 3.0 * uniform(engine);
    flat.yaw_rate_radps = 2.0 * uniform(engine);
    const FlatState state = flatToState(flat, 0.0);
    const TiltRateMap map = thrustAndTiltRate(flat.acceleration, flat.jerk);
    const double wxy2 = state.rate_B_radps.head<2>().squaredNorm();
    EXPECT_NEAR(map.tilt_rate_squared, wxy2, 1e-12 * (1.0 + wxy2)) << trial;
    EXPECT_NEAR(map.thrust_squared, state.thrust_mps2 * state.thrust_mps2, 1e-10) << trial;
  }
}

TEST(Flatness, TheTiltRateMapsGradientsAgreeWithCentralDifferences) {
  std::mt19937_64 engine(12);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d a = 5.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    const Eigen::Vector3d j = 8.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    const TiltRateMap map = thrustAndTiltRate(a, j);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      const TiltRateMap ap = thrustAndTiltRate(a + e, j), am = thrustAndTiltRate(a - e, j);
      const TiltRateMap jp = thrustAndTiltRate(a, j + e), jm = thrustAndTiltRate(a, j - e);
      // Values of order 1-100; central differences O(h^2) plus round-off 1e-16 * 100 / 1e-6.
      EXPECT_NEAR(map.dthrust_squared_da(k), (ap.thrust_squared - am.thrust_squared) / (2 * h), 1e-6);
      EXPECT_NEAR(map.dtilt_rate_squared_da(k), (ap.tilt_rate_squared - am.tilt_rate_squared) / (2 * h), 1e-7);
      EXPECT_NEAR(map.dtilt_rate_squared_dj(k), (jp.tilt_rate_squared - jm.tilt_rate_squared) / (2 * h), 1e-7);
    }
  }
}

TEST(Flatness, AYawRateWithinTheAllowanceKeepsTheBodyYawRateWithinItsLimit) {
  // The bound |wz| <= (|psi'| + |z_B'| sin(tilt)) / cos(tilt) on random, strongly tilted flat
  // outputs: a yaw rate at the allowance never gives |wz| above the limit, and the bound is
  // reached within 20 % somewhere (it is not vacuous).
  std::mt19937_64 engine(13);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  double tightest = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    FlatOutput flat;
    flat.acceleration = 7.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    flat.jerk = 12.0 * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    flat.yaw_rad = 3.14 * uniform(engine);
    const double limit = 3.14;
    const double allowance = yawRateAllowance(flat.acceleration, flat.jerk, limit);
    if (allowance <= 0.0) continue;
    flat.yaw_rate_radps = uniform(engine) > 0.0 ? allowance : -allowance;
    const double wz = std::abs(flatToState(flat, 0.0).rate_B_radps.z());
    EXPECT_LE(wz, limit * (1.0 + 1e-12)) << trial;
    tightest = std::max(tightest, wz / limit);
  }
  EXPECT_GT(tightest, 0.8);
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
