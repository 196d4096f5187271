#pragma once
// PX4's side of MAVLink that coni relies on (docs/vehicle.md): the ids of its systems and
// components, the commands that change mode and arm, HEARTBEAT's flags and PX4's custom_mode.
// Values are those of MAVLink's common message set and PX4's px4_custom_mode.
#include <cstdint>
#include <string>

#include "coni/mavlink/messages.hpp"

namespace coni::px4 {

// MAV_COMPONENT
inline constexpr std::uint8_t kAutopilotComponent = 1;         // MAV_COMP_ID_AUTOPILOT1
inline constexpr std::uint8_t kOnboardComputerComponent = 191;  // MAV_COMP_ID_ONBOARD_COMPUTER
// MAV_TYPE, MAV_AUTOPILOT, MAV_STATE
inline constexpr std::uint8_t kTypeQuadrotor = 2;
inline constexpr std::uint8_t kTypeOnboardController = 18;
inline constexpr std::uint8_t kAutopilotInvalid = 8;  // what a component that is not an autopilot sends
inline constexpr std::uint8_t kAutopilotPx4 = 12;
inline constexpr std::uint8_t kStateStandby = 3;
inline constexpr std::uint8_t kStateActive = 4;
inline constexpr std::uint8_t kStateCritical = 5;
// MAV_MODE_FLAG bits of HEARTBEAT.base_mode
inline constexpr std::uint8_t kModeFlagCustomModeEnabled = 1;
inline constexpr std::uint8_t kModeFlagSafetyArmed = 128;
// MAV_CMD
inline constexpr std::uint16_t kCommandDoSetMode = 176;          // param1 base mode (1: custom), param2 PX4 main mode
inline constexpr std::uint16_t kCommandComponentArmDisarm = 400;  // param1 1 arm, 0 disarm; param2 kForceMagic forces
inline constexpr float kForceMagic = 21196.0f;
// MAV_RESULT
enum class CommandResult : std::uint8_t {
  kAccepted = 0, kTemporarilyRejected = 1, kDenied = 2, kUnsupported = 3, kFailed = 4, kInProgress = 5, kCancelled = 6,
};
const char* commandResultName(std::uint8_t result);  // "accepted", "temporarily-rejected", ...; "unknown" beyond
// MAV_FRAME_BODY_FRD: the frame of the relative ODOMETRY's pose and velocity.
inline constexpr std::uint8_t kFrameBodyFrd = 12;
// MAV_FRAME_LOCAL_NED: the frame of the autopilot's own ODOMETRY (not the relative state).
inline constexpr std::uint8_t kFrameLocalNed = 1;
// MAV_SEVERITY
inline constexpr std::uint8_t kSeverityCritical = 2;
inline constexpr std::uint8_t kSeverityWarning = 4;
inline constexpr std::uint8_t kSeverityInfo = 6;
// SET_ATTITUDE_TARGET.type_mask: attitude ignored, body rates and thrust used.
inline constexpr std::uint8_t kTypeMaskAttitudeIgnore = 128;

// PX4's custom_mode: main mode in bits 16-23, sub mode in bits 24-31.
enum class MainMode : std::uint8_t {
  kManual = 1, kAltitude = 2, kPosition = 3, kAuto = 4, kAcro = 5, kOffboard = 6, kStabilized = 7,
};
enum class AutoSubMode : std::uint8_t { kReady = 1, kTakeoff = 2, kLoiter = 3, kMission = 4, kReturn = 5, kLand = 6 };
inline constexpr std::uint32_t customMode(MainMode main, std::uint8_t sub = 0) {
  return (static_cast<std::uint32_t>(main) << 16) | (static_cast<std::uint32_t>(sub) << 24);
}
inline constexpr std::uint8_t mainModeOf(std::uint32_t custom_mode) { return static_cast<std::uint8_t>(custom_mode >> 16); }
inline constexpr std::uint8_t subModeOf(std::uint32_t custom_mode) { return static_cast<std::uint8_t>(custom_mode >> 24); }
// "offboard", "position", "auto.land", ...; "mode 0x..." for one PX4 does not define.
std::string modeName(std::uint32_t custom_mode);

inline bool isArmed(const mavlink::Heartbeat& h) { return (h.base_mode & kModeFlagSafetyArmed) != 0; }
inline bool isOffboard(const mavlink::Heartbeat& h) {
  return (h.base_mode & kModeFlagCustomModeEnabled) != 0 && mainModeOf(h.custom_mode) == static_cast<std::uint8_t>(MainMode::kOffboard);
}

// The commands an offboard computer sends (target: the autopilot of `system_id`).
mavlink::CommandLong setOffboardModeCommand(std::uint8_t system_id);
mavlink::CommandLong armDisarmCommand(std::uint8_t system_id, bool arm);

}  // namespace coni::px4
