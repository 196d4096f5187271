#pragma once
// The MAVLink 2 messages coni speaks (docs/mavlink.md), as plain structs. Names, types and
// meanings are those of MAVLink's common message set (common.xml); a member's name adds the
// unit where MAVLink gives one. Members are listed in common.xml's declaration order, the
// extension fields last; the wire order (largest type first) is the codec's business.
#include <array>
#include <cstdint>

namespace coni::mavlink {

struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  static constexpr const char* kName = "HEARTBEAT";
  std::uint8_t type = 0;             // MAV_TYPE
  std::uint8_t autopilot = 0;        // MAV_AUTOPILOT
  std::uint8_t base_mode = 0;        // MAV_MODE_FLAG bits
  std::uint32_t custom_mode = 0;     // the autopilot's own mode
  std::uint8_t system_status = 0;    // MAV_STATE
  std::uint8_t mavlink_version = 3;  // what MAVLink 2 senders put here
};

// The attitude and body rates an offboard controller commands.
struct SetAttitudeTarget {
  static constexpr std::uint32_t kId = 82;
  static constexpr const char* kName = "SET_ATTITUDE_TARGET";
  std::uint32_t time_boot_ms = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t type_mask = 0;                   // ATTITUDE_TARGET_TYPEMASK: a set bit ignores that input
  std::array<float, 4> q{};                     // (w, x, y, z)
  float body_roll_rate_radps = 0.0f;
  float body_pitch_rate_radps = 0.0f;
  float body_yaw_rate_radps = 0.0f;
  float thrust_normalised = 0.0f;               // collective, 0..1 (-1..1 with reverse thrust)
  std::array<float, 3> thrust_body_normalised{};  // extension: thrust in the body frame, -1..1
};

struct AttitudeQuaternion {
  static constexpr std::uint32_t kId = 31;
  static constexpr const char* kName = "ATTITUDE_QUATERNION";
  std::uint32_t time_boot_ms = 0;
  float q1 = 0.0f, q2 = 0.0f, q3 = 0.0f, q4 = 0.0f;  // (w, x, y, z)
  float rollspeed_radps = 0.0f;
  float pitchspeed_radps = 0.0f;
  float yawspeed_radps = 0.0f;
  std::array<float, 4> repr_offset_q{};  // extension: rotation to the display frame, (w, x, y, z)
};

struct HighresImu {
  static constexpr std::uint32_t kId = 105;
  static constexpr const char* kName = "HIGHRES_IMU";
  std::uint64_t time_usec = 0;
  float xacc_mps2 = 0.0f, yacc_mps2 = 0.0f, zacc_mps2 = 0.0f;
  float xgyro_radps = 0.0f, ygyro_radps = 0.0f, zgyro_radps = 0.0f;
  float xmag_gauss = 0.0f, ymag_gauss = 0.0f, zmag_gauss = 0.0f;
  float abs_pressure_hpa = 0.0f;
  float diff_pressure_hpa = 0.0f;
  float pressure_alt = 0.0f;  // MAVLink gives it no unit
  float temperature_degc = 0.0f;
  std::uint16_t fields_updated = 0;  // HIGHRES_IMU_UPDATED_FLAGS
  std::uint8_t id = 0;               // extension: which IMU
};

struct Odometry {
  static constexpr std::uint32_t kId = 331;
  static constexpr const char* kName = "ODOMETRY";
  std::uint64_t time_usec = 0;
  std::uint8_t frame_id = 0;        // MAV_FRAME of the pose
  std::uint8_t child_frame_id = 0;  // MAV_FRAME of the velocities
  float x_m = 0.0f, y_m = 0.0f, z_m = 0.0f;
  std::array<float, 4> q{};  // (w, x, y, z)
  float vx_mps = 0.0f, vy_mps = 0.0f, vz_mps = 0.0f;
  float rollspeed_radps = 0.0f, pitchspeed_radps = 0.0f, yawspeed_radps = 0.0f;
  std::array<float, 21> pose_covariance{};      // upper triangle of the 6x6, row-major
  std::array<float, 21> velocity_covariance{};  // the same for the velocities
  std::uint8_t reset_counter = 0;   // extension
  std::uint8_t estimator_type = 0;  // extension: MAV_ESTIMATOR_TYPE
  std::int8_t quality_percent = 0;  // extension: -1 failed, 0 unknown, 1..100
};

struct Timesync {
  static constexpr std::uint32_t kId = 111;
  static constexpr const char* kName = "TIMESYNC";
  std::int64_t tc1_ns = 0;  // 0 in a request
  std::int64_t ts1_ns = 0;
  std::uint8_t target_system = 0;     // extension
  std::uint8_t target_component = 0;  // extension
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  static constexpr const char* kName = "COMMAND_LONG";
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint16_t command = 0;  // MAV_CMD
  std::uint8_t confirmation = 0;
  float param1 = 0.0f, param2 = 0.0f, param3 = 0.0f, param4 = 0.0f, param5 = 0.0f, param6 = 0.0f, param7 = 0.0f;
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  static constexpr const char* kName = "COMMAND_ACK";
  std::uint16_t command = 0;            // MAV_CMD
  std::uint8_t result = 0;              // MAV_RESULT
  std::uint8_t progress_percent = 0;    // extension
  std::int32_t result_param2 = 0;       // extension
  std::uint8_t target_system = 0;       // extension
  std::uint8_t target_component = 0;   // extension
};

struct Statustext {
  static constexpr std::uint32_t kId = 253;
  static constexpr const char* kName = "STATUSTEXT";
  std::uint8_t severity = 0;      // MAV_SEVERITY
  std::array<char, 50> text{};    // NUL-terminated unless all 50 are used
  std::uint16_t id = 0;           // extension: a multi-chunk text's id
  std::uint8_t chunk_seq = 0;     // extension
};

}  // namespace coni::mavlink
