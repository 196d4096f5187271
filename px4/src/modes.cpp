#include "coni/px4/modes.hpp"

#include <cstdio>

namespace coni::px4 {

const char* commandResultName(std::uint8_t result) {
  switch (static_cast<CommandResult>(result)) {
    case CommandResult::kAccepted: return "accepted";
    case CommandResult::kTemporarilyRejected: return "temporarily-rejected";
    case CommandResult::kDenied: return "denied";
    case CommandResult::kUnsupported: return "unsupported";
    case CommandResult::kFailed: return "failed";
    case CommandResult::kInProgress: return "in-progress";
    case CommandResult::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::string modeName(std::uint32_t custom_mode) {
  const std::uint8_t sub = subModeOf(custom_mode);
  switch (static_cast<MainMode>(mainModeOf(custom_mode))) {
    case MainMode::kManual: return "manual";
    case MainMode::kAltitude: return "altitude";
    case MainMode::kPosition: return "position";
    case MainMode::kAcro: return "acro";
    case MainMode::kOffboard: return "offboard";
    case MainMode::kStabilized: return "stabilized";
    case MainMode::kAuto:
      switch (static_cast<AutoSubMode>(sub)) {
        case AutoSubMode::kReady: return "auto.ready";
        case AutoSubMode::kTakeoff: return "auto.takeoff";
        case AutoSubMode::kLoiter: return "auto.loiter";
        case AutoSubMode::kMission: return "auto.mission";
        case AutoSubMode::kReturn: return "auto.return";
        case AutoSubMode::kLand: return "auto.land";
      }
      break;
  }
  char text[24];
  std::snprintf(text, sizeof text, "mode 0x%08x", static_cast<unsigned>(custom_mode));
  return text;
}

mavlink::CommandLong setOffboardModeCommand(std::uint8_t system_id) {
  mavlink::CommandLong command;
  command.target_system = system_id;
  command.target_component = kAutopilotComponent;
  command.command = kCommandDoSetMode;
  command.param1 = kModeFlagCustomModeEnabled;
  command.param2 = static_cast<float>(MainMode::kOffboard);
  return command;
}

mavlink::CommandLong armDisarmCommand(std::uint8_t system_id, bool arm) {
  mavlink::CommandLong command;
  command.target_system = system_id;
  command.target_component = kAutopilotComponent;
  command.command = kCommandComponentArmDisarm;
  command.param1 = arm ? 1.0f : 0.0f;
  return command;
}

}  // namespace coni::px4
