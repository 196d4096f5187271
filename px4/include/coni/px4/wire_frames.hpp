#pragma once
// coni's quantities in and out of MAVLink's messages (docs/vehicle.md). coni's frames are FLU
// (x forward, y left, z up: N, B) and W is z up; on the wire bodies are FRD (x forward, y right,
// z down) and PX4's world is NED. The two body conventions differ by a half turn about x, so a
// vector converts as (x, -y, -z) and a rotation between two bodies as (w, x, -y, -z); W is taken
// as ENU (x east, y north), so PX4's NED world is W's (y, x, -z). Each function has its inverse
// here, for the onboard runtime and the vehicle simulator to convert one way.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/mavlink/messages.hpp"
#include "coni/mpc/relative_model.hpp"

namespace coni::px4 {

// A vector between FLU and FRD axes (the map is its own inverse).
inline Eigen::Vector3d flipFluFrd(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
// The rotation between two bodies, q_AB with both FLU from both FRD (its own inverse).
Eigen::Quaterniond flipFluFrd(const Eigen::Quaterniond& q_AB);
// A world vector between W (ENU) and PX4's local NED: (y, x, -z) (the map is its own inverse).
inline Eigen::Vector3d nedFromWorld(const Eigen::Vector3d& v_W) { return {v_W.y(), v_W.x(), -v_W.z()}; }
inline Eigen::Vector3d worldFromNed(const Eigen::Vector3d& v_ned) { return {v_ned.y(), v_ned.x(), -v_ned.z()}; }
// The quadrotor's world attitude: q_WB (W ENU, B FLU) from PX4's q (NED to FRD body), and back.
Eigen::Quaterniond worldFluFromNedFrd(const Eigen::Quaterniond& q_ned_frd);
Eigen::Quaterniond nedFrdFromWorldFlu(const Eigen::Quaterniond& q_WB);

// The relative state of the localisation system's ODOMETRY: the quadrotor's position in the
// target's body axes (FRD), its time derivative in those axes, the quadrotor's FRD body relative
// to the target's FRD body; frame_id and child_frame_id MAV_FRAME_BODY_FRD.
enum class OdometryCheck { kOk, kWrongFrame, kNonFinite, kNotUnitQuaternion };
const char* odometryCheckName(OdometryCheck check);  // "ok", "wrong-frame", ...
// The quaternion is accepted within kUnitQuaternionTolerance of unit norm and normalised;
// `state` is untouched unless kOk.
inline constexpr double kUnitQuaternionTolerance = 1e-3;
OdometryCheck relativeStateFromOdometry(const mavlink::Odometry& odometry, mpc::RelativeState& state);
// Covariances unknown (NaN in their first element, as MAVLink asks), quality unknown.
mavlink::Odometry odometryFromRelativeState(const mpc::RelativeState& state, std::uint64_t time_usec);

// An IMU's HIGHRES_IMU: specific force and body rate in FRD (at rest z reads -9.81 m/s^2), as
// coni's FLU; the accelerometer's and gyro's six fields_updated bits must be set.
inline constexpr std::uint16_t kImuAccelGyroFields = 0x3F;
enum class ImuCheck { kOk, kMissingFields, kNonFinite };
const char* imuCheckName(ImuCheck check);
// The target's IMU as the estimator takes it (f, Omega in N; beta zero: MAVLink carries none).
ImuCheck frameMotionFromHighresImu(const mavlink::HighresImu& imu, mpc::FrameMotion& raw);
mavlink::HighresImu highresImuFromFlu(const Eigen::Vector3d& specific_force_mps2, const Eigen::Vector3d& rate_radps,
                                      std::uint64_t time_usec);

// Thrust: PX4's normalised collective thrust is taken as proportional to the mass-normalised
// thrust, hover_throttle at g: normalised = clamp(hover_throttle * thrust / g, 0, 1), so 1 is
// g / hover_throttle (the vehicle description's hover throttle; docs/vehicle.md calibrates it).
double normalisedThrust(double thrust_mps2, double hover_throttle);
double thrustFromNormalised(double normalised, double hover_throttle);

// The setpoint of a command: type_mask kTypeMaskAttitudeIgnore (body rates and thrust), body
// rates FLU to FRD (p, -q, -r), thrust normalised. The command must be finite.
mavlink::SetAttitudeTarget setpointFromCommand(const mpc::Command& command, double hover_throttle, std::uint32_t time_boot_ms,
                                               std::uint8_t target_system, std::uint8_t target_component);
// The command a setpoint asks for (what the vehicle simulator obeys); its attitude is ignored.
mpc::Command commandFromSetpoint(const mavlink::SetAttitudeTarget& setpoint, double hover_throttle);

}  // namespace coni::px4
