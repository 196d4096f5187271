#include "coni/px4/wire_frames.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coni/common/physics.hpp"
#include "coni/px4/modes.hpp"

namespace coni::px4 {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

Eigen::Quaterniond flipFluFrd(const Eigen::Quaterniond& q_AB) {
  // S R S with S = diag(1, -1, -1), the half turn about x: the vector part's y and z flip.
  return {q_AB.w(), q_AB.x(), -q_AB.y(), -q_AB.z()};
}

namespace {

// R_ENU_NED: NED's north is W's y, east W's x, down W's -z (a half turn about (1, 1, 0)/sqrt 2).
const Eigen::Quaterniond& enuFromNed() {
  static const Eigen::Quaterniond q(0.0, std::sqrt(0.5), std::sqrt(0.5), 0.0);
  return q;
}
// R_FRD_FLU: the half turn about x.
const Eigen::Quaterniond& frdFromFlu() {
  static const Eigen::Quaterniond q(0.0, 1.0, 0.0, 0.0);
  return q;
}

}  // namespace

Eigen::Quaterniond worldFluFromNedFrd(const Eigen::Quaterniond& q_ned_frd) {
  return (enuFromNed() * q_ned_frd * frdFromFlu()).normalized();
}

Eigen::Quaterniond nedFrdFromWorldFlu(const Eigen::Quaterniond& q_WB) {
  return (enuFromNed().conjugate() * q_WB * frdFromFlu().conjugate()).normalized();
}

const char* odometryCheckName(OdometryCheck check) {
  switch (check) {
    case OdometryCheck::kOk: return "ok";
    case OdometryCheck::kWrongFrame: return "wrong-frame";
    case OdometryCheck::kNonFinite: return "non-finite";
    case OdometryCheck::kNotUnitQuaternion: return "not-unit-quaternion";
  }
  return "unknown";
}

OdometryCheck relativeStateFromOdometry(const mavlink::Odometry& odometry, mpc::RelativeState& state) {
  if (odometry.frame_id != kFrameBodyFrd || odometry.child_frame_id != kFrameBodyFrd) return OdometryCheck::kWrongFrame;
  const Eigen::Vector3d p_frd(odometry.x_m, odometry.y_m, odometry.z_m);
  const Eigen::Vector3d v_frd(odometry.vx_mps, odometry.vy_mps, odometry.vz_mps);
  const Eigen::Quaterniond q_frd(odometry.q[0], odometry.q[1], odometry.q[2], odometry.q[3]);
  if (!finite(p_frd) || !finite(v_frd) || !q_frd.coeffs().allFinite()) return OdometryCheck::kNonFinite;
  if (std::abs(q_frd.norm() - 1.0) > kUnitQuaternionTolerance) return OdometryCheck::kNotUnitQuaternion;
  state.p_N_m = flipFluFrd(p_frd);
  state.v_N_mps = flipFluFrd(v_frd);
  state.q_NB = flipFluFrd(q_frd.normalized());
  return OdometryCheck::kOk;
}

mavlink::Odometry odometryFromRelativeState(const mpc::RelativeState& state, std::uint64_t time_usec) {
  mavlink::Odometry odometry;
  odometry.time_usec = time_usec;
  odometry.frame_id = kFrameBodyFrd;
  odometry.child_frame_id = kFrameBodyFrd;
  const Eigen::Vector3d p = flipFluFrd(state.p_N_m), v = flipFluFrd(state.v_N_mps);
  const Eigen::Quaterniond q = flipFluFrd(state.q_NB);
  odometry.x_m = static_cast<float>(p.x());
  odometry.y_m = static_cast<float>(p.y());
  odometry.z_m = static_cast<float>(p.z());
  odometry.vx_mps = static_cast<float>(v.x());
  odometry.vy_mps = static_cast<float>(v.y());
  odometry.vz_mps = static_cast<float>(v.z());
  odometry.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  // Body rates unknown to the localisation: NaN, as MAVLink marks an unknown value.
  odometry.rollspeed_radps = odometry.pitchspeed_radps = odometry.yawspeed_radps = std::numeric_limits<float>::quiet_NaN();
  odometry.pose_covariance[0] = std::numeric_limits<float>::quiet_NaN();
  odometry.velocity_covariance[0] = std::numeric_limits<float>::quiet_NaN();
  return odometry;
}

const char* imuCheckName(ImuCheck check) {
  switch (check) {
    case ImuCheck::kOk: return "ok";
    case ImuCheck::kMissingFields: return "missing-fields";
    case ImuCheck::kNonFinite: return "non-finite";
  }
  return "unknown";
}

ImuCheck frameMotionFromHighresImu(const mavlink::HighresImu& imu, mpc::FrameMotion& raw) {
  if ((imu.fields_updated & kImuAccelGyroFields) != kImuAccelGyroFields) return ImuCheck::kMissingFields;
  const Eigen::Vector3d f_frd(imu.xacc_mps2, imu.yacc_mps2, imu.zacc_mps2);
  const Eigen::Vector3d w_frd(imu.xgyro_radps, imu.ygyro_radps, imu.zgyro_radps);
  if (!finite(f_frd) || !finite(w_frd)) return ImuCheck::kNonFinite;
  raw.specific_force_N_mps2 = flipFluFrd(f_frd);
  raw.rate_N_radps = flipFluFrd(w_frd);
  raw.angular_accel_N_radps2.setZero();
  return ImuCheck::kOk;
}

mavlink::HighresImu highresImuFromFlu(const Eigen::Vector3d& specific_force_mps2, const Eigen::Vector3d& rate_radps,
                                      std::uint64_t time_usec) {
  mavlink::HighresImu imu;
  imu.time_usec = time_usec;
  const Eigen::Vector3d f = flipFluFrd(specific_force_mps2), w = flipFluFrd(rate_radps);
  imu.xacc_mps2 = static_cast<float>(f.x());
  imu.yacc_mps2 = static_cast<float>(f.y());
  imu.zacc_mps2 = static_cast<float>(f.z());
  imu.xgyro_radps = static_cast<float>(w.x());
  imu.ygyro_radps = static_cast<float>(w.y());
  imu.zgyro_radps = static_cast<float>(w.z());
  imu.fields_updated = kImuAccelGyroFields;
  return imu;
}

double normalisedThrust(double thrust_mps2, double hover_throttle) {
  return std::clamp(hover_throttle * thrust_mps2 / kGravity_mps2, 0.0, 1.0);
}

double thrustFromNormalised(double normalised, double hover_throttle) {
  return std::clamp(normalised, 0.0, 1.0) * kGravity_mps2 / hover_throttle;
}

mavlink::SetAttitudeTarget setpointFromCommand(const mpc::Command& command, double hover_throttle, std::uint32_t time_boot_ms,
                                               std::uint8_t target_system, std::uint8_t target_component) {
  mavlink::SetAttitudeTarget setpoint;
  setpoint.time_boot_ms = time_boot_ms;
  setpoint.target_system = target_system;
  setpoint.target_component = target_component;
  setpoint.type_mask = kTypeMaskAttitudeIgnore;
  setpoint.q = {1.0f, 0.0f, 0.0f, 0.0f};  // ignored, but a valid quaternion for receivers that check
  const Eigen::Vector3d rate_frd = flipFluFrd(command.rate_B_radps);
  setpoint.body_roll_rate_radps = static_cast<float>(rate_frd.x());
  setpoint.body_pitch_rate_radps = static_cast<float>(rate_frd.y());
  setpoint.body_yaw_rate_radps = static_cast<float>(rate_frd.z());
  setpoint.thrust_normalised = static_cast<float>(normalisedThrust(command.thrust_mps2, hover_throttle));
  return setpoint;
}

mpc::Command commandFromSetpoint(const mavlink::SetAttitudeTarget& setpoint, double hover_throttle) {
  mpc::Command command;
  command.rate_B_radps =
      flipFluFrd(Eigen::Vector3d(setpoint.body_roll_rate_radps, setpoint.body_pitch_rate_radps, setpoint.body_yaw_rate_radps));
  command.thrust_mps2 = thrustFromNormalised(setpoint.thrust_normalised, hover_throttle);
  return command;
}

}  // namespace coni::px4
