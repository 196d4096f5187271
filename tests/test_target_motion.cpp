// Target motions: every derivative they report agrees with differences of the quantity
// below it, and each motion is the one its name promises.
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/rotation.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {
namespace {

MotionConfig motionOf(const std::string& type) {
  MotionConfig config;
  config.type = type;
  config.speed_mps = 1.2;
  config.yaw_rate_radps = 0.6;
  config.s_curve.speed_amplitude_mps = 0.3;
  return config;
}

class EveryMotion : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryMotion, DerivativesAgreeWithCentralDifferences) {
  const TargetMotion motion(motionOf(GetParam()), 5);
  // h = 1e-4: truncation O(h^2) * third derivative (< 1e1) plus round-off 1e-16 * 1e2 / h:
  // about 1e-7 at worst; 1e-6 leaves room and still catches any wrong term.
  const double h = 1e-4, tolerance = 1e-6;
  for (double t : {0.3, 1.0, 1.99, 2.5, 7.3, 12.0}) {
    const TargetState now = motion.at(t), plus = motion.at(t + h), minus = motion.at(t - h);
    EXPECT_LT((now.velocity_W_mps - (plus.position_W_m - minus.position_W_m) / (2 * h)).norm(), tolerance) << t;
    EXPECT_LT((now.acceleration_W_mps2 - (plus.velocity_W_mps - minus.velocity_W_mps) / (2 * h)).norm(), tolerance) << t;
    EXPECT_LT((now.angular_accel_N_radps2 - (plus.rate_N_radps - minus.rate_N_radps) / (2 * h)).norm(), tolerance) << t;
    // q_dot = 1/2 q (x) (0, Omega): the body rate is the one of the attitude.
    const Eigen::Vector4d q_dot = (toWxyz(plus.q_WN) - toWxyz(minus.q_WN)) / (2 * h);
    const Eigen::Vector4d expected =
        0.5 * quaternionLeftMatrix(toWxyz(now.q_WN)) *
        Eigen::Vector4d(0.0, now.rate_N_radps.x(), now.rate_N_radps.y(), now.rate_N_radps.z());
    EXPECT_LT((q_dot - expected).norm(), tolerance) << t;
  }
}

TEST_P(EveryMotion, SameSeedSameMotionBitForBit) {
  const TargetMotion a(motionOf(GetParam()), 9), b(motionOf(GetParam()), 9);
  for (double t : {0.5, 3.0, 17.0}) {
    EXPECT_EQ(a.at(t).position_W_m, b.at(t).position_W_m);
    EXPECT_EQ(a.at(t).rate_N_radps, b.at(t).rate_N_radps);
  }
}

TEST_P(EveryMotion, StartsFromRestAtTheConfiguredPose) {
  MotionConfig config = motionOf(GetParam());
  config.initial_position_W_m = {3.0, -2.0, 0.0};
  const TargetState start = TargetMotion(config, 1).at(0.0);
  EXPECT_LT((start.position_W_m - config.initial_position_W_m).norm(), 1e-15);
  EXPECT_LT(start.velocity_W_mps.head<2>().norm(), 1e-15);
}

INSTANTIATE_TEST_SUITE_P(Motions, EveryMotion, ::testing::Values("still", "circle", "s-curve", "random", "deck"));

TEST(Motion, StillTargetReadsGravityOnly) {
  const TargetState state = TargetMotion(motionOf("still"), 1).at(5.0);
  EXPECT_LT((state.exactImu().specific_force_N_mps2 - Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-15);
  EXPECT_EQ(state.rate_N_radps.norm(), 0.0);
  EXPECT_EQ(state.position_W_m.norm(), 0.0);
}

TEST(Motion, CircleAfterTheRampHasSpeedVYawRateOmegaAndRadiusVOverOmega) {
  MotionConfig config = motionOf("circle");
  config.speed_mps = 1.0;
  config.yaw_rate_radps = 0.5;
  const TargetMotion motion(config, 1);
  // Centre of the circle from one point: position + R * (left normal of the heading).
  const double radius = config.speed_mps / config.yaw_rate_radps;
  auto centre = [&](double t) {
    const TargetState s = motion.at(t);
    const Eigen::Vector3d left = s.q_WN * Eigen::Vector3d::UnitY();
    return Eigen::Vector3d(s.position_W_m + radius * left);
  };
  const Eigen::Vector3d c0 = centre(3.0);
  for (double t : {3.0, 5.5, 9.0, 20.0}) {
    const TargetState s = motion.at(t);
    EXPECT_NEAR(s.velocity_W_mps.norm(), 1.0, 1e-12);
    EXPECT_NEAR(s.rate_N_radps.z(), 0.5, 1e-12);
    EXPECT_LT(s.angular_accel_N_radps2.norm(), 1e-12);
    // Quadrature of the position: the centre stays put to round-off.
    EXPECT_LT((centre(t) - c0).norm(), 1e-10) << t;
    // The paper's v: forward speed in N; centripetal force v * omega to the left.
    const Eigen::Vector3d f = s.exactImu().specific_force_N_mps2;
    EXPECT_LT((f - Eigen::Vector3d(0.0, 0.5, 9.81)).norm(), 1e-12);
  }
}

// The position (a knot table plus, after the ramp, a circle's arc in closed form) is the
// integral of the velocity (from the jets, independent of it): composite Simpson with
// 1 ms steps, error about 1e-15 per metre here; also between knots and across the ramp's end.
TEST(Motion, CirclePositionIsTheIntegralOfItsVelocity) {
  for (const char* type : {"circle", "deck"}) {
    for (double omega : {0.6, -1.7, 0.0}) {
      MotionConfig config = motionOf(type);
      config.yaw_rate_radps = omega;
      const TargetMotion motion(config, 1);
      const double h = 1e-3;
      Eigen::Vector2d integral = Eigen::Vector2d::Zero();
      double t = 0.0;
      for (double end : {0.95, 2.0, 2.0437, 5.3561, 12.0}) {
        for (; t + 2 * h <= end + 1e-12; t += 2 * h) {
          integral += (h / 3.0) * (motion.at(t).velocity_W_mps.head<2>() + 4.0 * motion.at(t + h).velocity_W_mps.head<2>() +
                                   motion.at(t + 2 * h).velocity_W_mps.head<2>());
        }
        const Eigen::Vector2d position = motion.at(t).position_W_m.head<2>() - config.initial_position_W_m.head<2>();
        EXPECT_LT((position - integral).norm(), 1e-9) << type << " omega " << omega << " t " << t;
      }
    }
  }
}

TEST(Motion, SCurveYawRateAlternates) {
  const TargetMotion motion(motionOf("s-curve"), 1);
  const double period = MotionConfig{}.s_curve.period_s;
  EXPECT_GT(motion.at(0.0).rate_N_radps.z(), 0.1);
  EXPECT_LT(motion.at(period / 2).rate_N_radps.z(), -0.1);
  EXPECT_GT(motion.at(period).rate_N_radps.z(), 0.1);
}

TEST(Motion, RandomMotionRespectsItsBoundsAndDependsOnTheSeed) {
  MotionConfig config = motionOf("random");
  const RandomMotionConfig& bounds = config.random;
  const TargetMotion motion(config, 3);
  double max_speed = 0.0, max_yaw_rate = 0.0, max_yaw_accel = 0.0, max_tangential_accel = 0.0;
  for (double t = config.ramp_s; t < 120.0; t += 0.05) {
    const TargetState s = motion.at(t);
    const double speed = s.velocity_W_mps.norm();
    max_speed = std::max(max_speed, speed);
    max_yaw_rate = std::max(max_yaw_rate, std::abs(s.rate_N_radps.z()));
    max_yaw_accel = std::max(max_yaw_accel, std::abs(s.angular_accel_N_radps2.z()));
    if (speed > 1e-9) max_tangential_accel = std::max(max_tangential_accel, std::abs(s.acceleration_W_mps2.dot(s.velocity_W_mps) / speed));
  }
  EXPECT_LE(max_speed, bounds.max_speed_mps + 1e-12);
  EXPECT_LE(max_yaw_rate, bounds.max_yaw_rate_radps + 1e-12);
  EXPECT_LE(max_yaw_accel, bounds.max_yaw_accel_radps2 + 1e-12);
  EXPECT_LE(max_tangential_accel, bounds.max_accel_mps2 + 1e-12);
  EXPECT_GT(max_speed, 0.3 * bounds.max_speed_mps);  // it does move
  EXPECT_NE(TargetMotion(config, 3).at(30.0).position_W_m, TargetMotion(config, 4).at(30.0).position_W_m);
}

TEST(Motion, DeckRollsAndPitchesSoBetaIsNotZero) {
  const MotionConfig config = motionOf("deck");
  const TargetMotion motion(config, 1);
  double max_beta_xy = 0.0, max_roll = 0.0;
  for (double t = 0.0; t < 20.0; t += 0.1) {
    const TargetState s = motion.at(t);
    max_beta_xy = std::max(max_beta_xy, s.angular_accel_N_radps2.head<2>().norm());
    const Eigen::Vector3d up = s.q_WN * Eigen::Vector3d::UnitZ();
    max_roll = std::max(max_roll, std::acos(std::min(1.0, up.z())));
  }
  EXPECT_GT(max_beta_xy, 0.05);
  EXPECT_LE(max_roll, config.deck.roll_amplitude_rad + config.deck.pitch_amplitude_rad + 1e-12);
  EXPECT_GT(max_roll, 0.5 * config.deck.roll_amplitude_rad);
}

// motionReads is what TargetMotion does: each MotionConfig key changed alone (from a base
// where every section is in play) moves a motion's state exactly when motionReads says the
// motion reads it; a key it does not read leaves every value bit for bit. The command line
// refuses the latter (sim::requireMotionReads), so this test is what keeps it honest.
TEST(Motion, EachMotionReadsExactlyTheKeysMotionReadsNames) {
  const std::vector<ConfigOverride> base = {{"s_curve.speed_amplitude_mps", "0.1"}, {"s_curve.speed_second_harmonic_mps", "0.02"},
                                            {"random.max_speed_mps", "10"}};
  // Each key with a changed value that changes the motion wherever it is read (the random
  // motion's yaw acceleration bound binds only below its yaw rate bound's share: 0.05).
  const std::vector<std::pair<std::string, std::string>> changes = {
      {"speed_mps", "0.7"}, {"yaw_rate_radps", "0.2"}, {"ramp_s", "1"}, {"initial_position_W_m", "[1, 2, 0]"},
      {"initial_yaw_rad", "0.3"}, {"s_curve.heading_amplitude_rad", "0.3"}, {"s_curve.period_s", "9"},
      {"s_curve.speed_amplitude_mps", "0.15"}, {"s_curve.speed_second_harmonic_mps", "0.04"}, {"s_curve.speed_period_s", "7"},
      {"random.max_speed_mps", "12"}, {"random.max_accel_mps2", "0.3"}, {"random.max_yaw_rate_radps", "0.3"},
      {"random.max_yaw_accel_radps2", "0.05"}, {"random.components", "3"}, {"deck.roll_amplitude_rad", "0.1"},
      {"deck.roll_period_s", "5"}, {"deck.pitch_amplitude_rad", "0.03"}, {"deck.pitch_period_s", "6"},
      {"deck.heave_amplitude_m", "0.1"}, {"deck.heave_period_s", "5"}};
  auto states = [](const MotionConfig& config) {
    const TargetMotion motion(config, 3);
    std::vector<double> values;
    for (double t : {0.5, 1.5, 3.0, 7.0}) {
      const TargetState s = motion.at(t);
      for (const Eigen::Vector3d* v : {&s.position_W_m, &s.velocity_W_mps, &s.acceleration_W_mps2, &s.rate_N_radps, &s.angular_accel_N_radps2})
        values.insert(values.end(), v->data(), v->data() + 3);
      values.insert(values.end(), s.q_WN.coeffs().data(), s.q_WN.coeffs().data() + 4);
    }
    return values;
  };
  for (const std::string& type : motionTypes()) {
    std::vector<ConfigOverride> overrides = base;
    overrides.push_back({"type", type});
    MotionConfig unchanged;
    loadConfigText("{}", "test", overrides, unchanged);
    const std::vector<double> before = states(unchanged);
    for (const auto& [key, value] : changes) {
      std::vector<ConfigOverride> changed_overrides = overrides;
      changed_overrides.push_back({key, value});
      MotionConfig changed;
      loadConfigText("{}", "test", changed_overrides, changed);
      EXPECT_EQ(states(changed) != before, motionReads(type, key)) << type << " and " << key;
    }
    EXPECT_TRUE(motionReads(type, "type"));
  }
  EXPECT_EQ(motionKeysRead("s-curve"), "speed_mps, ramp_s, initial_position_W_m, initial_yaw_rad, s_curve.*");
  EXPECT_FALSE(motionReads("circle", "deck"));
  EXPECT_TRUE(motionReads("deck", "deck"));
}

TEST(Motion, InvalidConfigsAreRejected) {
  MotionConfig config;
  config.type = "spiral";
  EXPECT_THROW(TargetMotion(config, 1), InputError);
  config = motionOf("s-curve");
  config.s_curve.speed_amplitude_mps = 5.0;
  EXPECT_THROW(TargetMotion(config, 1), InputError);
  EXPECT_THROW(TargetMotion(motionOf("still"), 1).at(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace coni::sim
