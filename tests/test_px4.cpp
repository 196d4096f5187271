// coni's quantities on PX4's wire (px4/): the FRD/FLU and NED/ENU conversions against rotation
// matrices built independently, the thrust normalisation, the setpoint's fields, and the checks
// that refuse what the runtime must not fly on.
#include <cmath>
#include <initializer_list>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "coni/common/physics.hpp"
#include "coni/px4/modes.hpp"
#include "coni/px4/wire_frames.hpp"
#include "support/uniform.hpp"

namespace {

using namespace coni;

const Eigen::Matrix3d kFlip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // FLU <-> FRD axes
Eigen::Matrix3d nedToEnu() {
  Eigen::Matrix3d m;
  m << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return m;
}

Eigen::Quaterniond randomQuaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

TEST(Px4Frames, ATargetAtRestReadsMinusGOnItsFrdZAndCarriesPlusGUpInN) {
  mavlink::HighresImu imu = px4::highresImuFromFlu({0.0, 0.0, kGravity_mps2}, {0.1, 0.2, 0.3}, 5);
  EXPECT_FLOAT_EQ(imu.zacc_mps2, -9.81f);
  EXPECT_FLOAT_EQ(imu.ygyro_radps, -0.2f);
  EXPECT_EQ(imu.fields_updated, px4::kImuAccelGyroFields);
  mpc::FrameMotion raw;
  raw.angular_accel_N_radps2.setOnes();
  ASSERT_EQ(px4::frameMotionFromHighresImu(imu, raw), px4::ImuCheck::kOk);
  EXPECT_NEAR(raw.specific_force_N_mps2.z(), kGravity_mps2, 1e-6);  // float on the wire: 1e-6 of 9.81
  EXPECT_NEAR((raw.rate_N_radps - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 0.0, 1e-7);
  EXPECT_EQ(raw.angular_accel_N_radps2, Eigen::Vector3d::Zero());  // MAVLink carries no beta
}

TEST(Px4Frames, AnImuWithoutItsAccelAndGyroFieldsOrWithNaNIsRefused) {
  mavlink::HighresImu imu = px4::highresImuFromFlu({0.0, 0.0, 9.81}, {0.0, 0.0, 0.0}, 1);
  mpc::FrameMotion raw;
  imu.fields_updated = 0x1F;  // z gyro not updated
  EXPECT_EQ(px4::frameMotionFromHighresImu(imu, raw), px4::ImuCheck::kMissingFields);
  imu.fields_updated = 0xFFFF;
  imu.xgyro_radps = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(px4::frameMotionFromHighresImu(imu, raw), px4::ImuCheck::kNonFinite);
  EXPECT_NEAR(raw.specific_force_N_mps2.z(), kGravity_mps2, 1e-12);  // untouched: the default
}

TEST(Px4Frames, TheRelativeOdometryIsTheStateInFrdAxesAndRoundTrips) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    mpc::RelativeState state;
    state.p_N_m = test::uniformVector3(rng) * 3.0;
    state.v_N_mps = test::uniformVector3(rng);
    state.q_NB = randomQuaternion(rng);
    const mavlink::Odometry odometry = px4::odometryFromRelativeState(state, 42);
    // Independently: FRD position = S p; the FRD bodies' rotation = S R S.
    const Eigen::Vector3d p_frd(odometry.x_m, odometry.y_m, odometry.z_m);
    EXPECT_NEAR((p_frd - kFlip * state.p_N_m).norm(), 0.0, 1e-5);
    const Eigen::Quaterniond q_frd(odometry.q[0], odometry.q[1], odometry.q[2], odometry.q[3]);
    EXPECT_NEAR((q_frd.toRotationMatrix() - kFlip * state.q_NB.toRotationMatrix() * kFlip).norm(), 0.0, 1e-6);
    EXPECT_EQ(odometry.frame_id, px4::kFrameBodyFrd);
    EXPECT_EQ(odometry.child_frame_id, px4::kFrameBodyFrd);
    mpc::RelativeState back;
    ASSERT_EQ(px4::relativeStateFromOdometry(odometry, back), px4::OdometryCheck::kOk);
    EXPECT_NEAR((back.p_N_m - state.p_N_m).norm(), 0.0, 1e-5);  // float: 1e-7 relative of 3 m, times a few
    EXPECT_NEAR((back.v_N_mps - state.v_N_mps).norm(), 0.0, 1e-6);
    EXPECT_NEAR(back.q_NB.angularDistance(state.q_NB), 0.0, 1e-6);
  }
  // Above the target (FLU z up) is negative z in FRD.
  mpc::RelativeState above;
  above.p_N_m = {0.0, 0.0, 2.0};
  EXPECT_FLOAT_EQ(px4::odometryFromRelativeState(above, 0).z_m, -2.0f);
}

TEST(Px4Frames, AnOdometryInAnotherFrameNonFiniteOrWithANonUnitQuaternionIsRefused) {
  const mavlink::Odometry good = px4::odometryFromRelativeState(mpc::RelativeState{}, 1);
  mpc::RelativeState state;
  state.p_N_m = {1.0, 2.0, 3.0};
  mavlink::Odometry odometry = good;
  odometry.frame_id = 1;  // MAV_FRAME_LOCAL_NED: PX4's own odometry, not the relative state
  EXPECT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kWrongFrame);
  odometry = good;
  odometry.child_frame_id = 8;
  EXPECT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kWrongFrame);
  odometry = good;
  odometry.vy_mps = std::numeric_limits<float>::infinity();
  EXPECT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kNonFinite);
  odometry = good;
  odometry.q = {0.9f, 0.0f, 0.0f, 0.0f};
  EXPECT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kNotUnitQuaternion);
  EXPECT_EQ(state.p_N_m, Eigen::Vector3d(1.0, 2.0, 3.0));  // untouched
  odometry.q = {1.0005f, 0.0f, 0.0f, 0.0f};  // within the tolerance: normalised
  ASSERT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kOk);
  EXPECT_NEAR(state.q_NB.norm(), 1.0, 1e-12);
}

TEST(Px4Frames, PX4sNedAttitudeIsTheWorldAttitudeInEnuAndFlu) {
  // Level, nose north: in W (ENU) the body's x points along W's y, its z (FLU: up) along W's z.
  const Eigen::Quaterniond level_north = px4::worldFluFromNedFrd(Eigen::Quaterniond::Identity());
  EXPECT_NEAR((level_north * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((level_north * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Quaterniond q_ned_frd = randomQuaternion(rng);
    const Eigen::Quaterniond q_WB = px4::worldFluFromNedFrd(q_ned_frd);
    EXPECT_NEAR((q_WB.toRotationMatrix() - nedToEnu() * q_ned_frd.toRotationMatrix() * kFlip).norm(), 0.0, 1e-12);
    EXPECT_NEAR(px4::nedFrdFromWorldFlu(q_WB).angularDistance(q_ned_frd), 0.0, 1e-9);
  }
}

TEST(Px4Frames, ThrustIsNormalisedThroughTheHoverThrottleAndClamped) {
  const double hover = 0.4926;
  EXPECT_NEAR(px4::normalisedThrust(kGravity_mps2, hover), hover, 1e-15);
  EXPECT_NEAR(px4::normalisedThrust(kGravity_mps2 / hover, hover), 1.0, 1e-15);
  EXPECT_EQ(px4::normalisedThrust(30.0, hover), 1.0);
  EXPECT_EQ(px4::normalisedThrust(-1.0, hover), 0.0);
  EXPECT_NEAR(px4::thrustFromNormalised(px4::normalisedThrust(12.3, hover), hover), 12.3, 1e-12);
}

TEST(Px4Frames, TheSetpointIgnoresAttitudeAndCarriesFrdRatesAndNormalisedThrust) {
  mpc::Command command;
  command.thrust_mps2 = 11.0;
  command.rate_B_radps = {0.5, -0.25, 1.5};
  const mavlink::SetAttitudeTarget setpoint = px4::setpointFromCommand(command, 0.5, 1234, 1, 1);
  EXPECT_EQ(setpoint.type_mask, 128);
  EXPECT_EQ(setpoint.time_boot_ms, 1234u);
  EXPECT_EQ(setpoint.target_system, 1);
  EXPECT_FLOAT_EQ(setpoint.body_roll_rate_radps, 0.5f);
  EXPECT_FLOAT_EQ(setpoint.body_pitch_rate_radps, 0.25f);
  EXPECT_FLOAT_EQ(setpoint.body_yaw_rate_radps, -1.5f);
  EXPECT_FLOAT_EQ(setpoint.thrust_normalised, static_cast<float>(0.5 * 11.0 / kGravity_mps2));
  const mpc::Command back = px4::commandFromSetpoint(setpoint, 0.5);
  EXPECT_NEAR(back.thrust_mps2, 11.0, 1e-6);
  EXPECT_NEAR((back.rate_B_radps - command.rate_B_radps).norm(), 0.0, 1e-7);
}

TEST(Px4Modes, CustomModeHeartbeatFlagsAndCommandsAreThoseOfPx4AndMavlink) {
  EXPECT_EQ(px4::customMode(px4::MainMode::kOffboard), 393216u);  // 6 << 16
  EXPECT_EQ(px4::modeName(px4::customMode(px4::MainMode::kOffboard)), "offboard");
  EXPECT_EQ(px4::modeName(px4::customMode(px4::MainMode::kAuto, 6)), "auto.land");
  EXPECT_EQ(px4::modeName(0x00090000u), "mode 0x00090000");
  mavlink::Heartbeat heartbeat;
  heartbeat.base_mode = px4::kModeFlagCustomModeEnabled | px4::kModeFlagSafetyArmed;
  heartbeat.custom_mode = px4::customMode(px4::MainMode::kOffboard);
  EXPECT_TRUE(px4::isArmed(heartbeat));
  EXPECT_TRUE(px4::isOffboard(heartbeat));
  heartbeat.custom_mode = px4::customMode(px4::MainMode::kPosition);
  EXPECT_FALSE(px4::isOffboard(heartbeat));
  const mavlink::CommandLong mode = px4::setOffboardModeCommand(1);
  EXPECT_EQ(mode.command, 176);
  EXPECT_EQ(mode.param1, 1.0f);
  EXPECT_EQ(mode.param2, 6.0f);
  const mavlink::CommandLong arm = px4::armDisarmCommand(1, true);
  EXPECT_EQ(arm.command, 400);
  EXPECT_EQ(arm.param1, 1.0f);
  EXPECT_EQ(px4::armDisarmCommand(1, false).param1, 0.0f);
  EXPECT_STREQ(px4::commandResultName(1), "temporarily-rejected");
}

}  // namespace

namespace coni::px4 {
namespace {

TEST(Px4Frames, AWorldVectorInLocalNedIsNorthEastDownAndAgreesWithTheAttitudeConversion) {
  // W is ENU: east (1, 0, 0) is NED's y, north (0, 1, 0) its x, up its -z.
  EXPECT_EQ(nedFromWorld(Eigen::Vector3d(1.0, 0.0, 0.0)), Eigen::Vector3d(0.0, 1.0, 0.0));
  EXPECT_EQ(nedFromWorld(Eigen::Vector3d(0.0, 1.0, 0.0)), Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(nedFromWorld(Eigen::Vector3d(0.0, 0.0, 1.0)), Eigen::Vector3d(0.0, 0.0, -1.0));
  const Eigen::Vector3d v(0.3, -1.7, 2.9);
  EXPECT_EQ(worldFromNed(nedFromWorld(v)), v);
  // A body's FRD axes rotated into NED by the attitude conversion are its FLU axes in W, mapped.
  const Eigen::Quaterniond q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 0.8).normalized()));
  const Eigen::Quaterniond q_ned_frd = nedFrdFromWorldFlu(q_WB);
  const std::initializer_list<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  for (const Eigen::Vector3d& axis : axes)
    EXPECT_LT((q_ned_frd * flipFluFrd(axis) - nedFromWorld(q_WB * axis)).norm(), 1e-12);
}

}  // namespace
}  // namespace coni::px4
