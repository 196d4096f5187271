#include "coni/vehicle_sim/autopilot.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace coni::vehicle_sim {
namespace {

constexpr std::uint32_t kPositionMode = px4::customMode(px4::MainMode::kPosition);
constexpr std::uint32_t kOffboardMode = px4::customMode(px4::MainMode::kOffboard);
constexpr std::uint32_t kHoldMode =
    px4::customMode(px4::MainMode::kAuto, static_cast<std::uint8_t>(px4::AutoSubMode::kLoiter));
// A pilot retries a refused switch or arming this often (a pilot flicks the switch again).
constexpr double kPilotRetry_s = 0.5;

bool isForce(float param) { return param == px4::kForceMagic; }

}  // namespace

void AutopilotConfig::visit(ConfigVisitor& v) {
  v.field("offboard_loss_timeout_s", offboard_loss_timeout_s, "COM_OF_LOSS_T: no setpoint this long leaves OFFBOARD into the failsafe",
          Range::closed(0.1, 60.0));
  v.field("arming_refused_after_boot_s", arming_refused_after_boot_s,
          "arming refused (Preflight Fail: heading estimate not stable) until this boot time",
          Range::closed(0.0, 600.0));
  v.field("offboard_stream_before_arming_s", offboard_stream_before_arming_s,
          "setpoints must have streamed this long before arming in OFFBOARD",
          Range::closed(0.0, 60.0));
  v.field("land_detect_s", land_detect_s, "on the deck at low thrust this long: landed, disarming allowed",
          Range::closed(0.0, 60.0));
  v.field("land_thrust_fraction", land_thrust_fraction, "low thrust for the land detector, as a fraction of hover thrust",
          Range::closed(0.0, 1.0));
  v.field("obc_loss_timeout_s", obc_loss_timeout_s, "COM_OBC_LOSS_T: the mission computer reported lost without its HEARTBEAT",
          Range::closed(0.5, 600.0));
  v.field("heartbeat_period_s", heartbeat_period_s, "the autopilot's HEARTBEAT period",
          Range::closed(0.05, 10.0));
  v.field("ack_mode_change_twice", ack_mode_change_twice, "ACK each accepted DO_SET_MODE twice, as PX4 sometimes does");
  v.field("pilot_offboard_at_s", pilot_offboard_at_s, "a pilot switches to OFFBOARD and arms at this boot time (< 0: never)",
          Range::atMost(3600.0));
}


mavlink::Statustext statustext(std::uint8_t severity, const std::string& text) {
  mavlink::Statustext message;
  message.severity = severity;
  std::memcpy(message.text.data(), text.data(), std::min(text.size(), message.text.size()));
  return message;
}

std::string statustextText(const mavlink::Statustext& message) {
  const auto end = std::find(message.text.begin(), message.text.end(), '\0');
  return std::string(message.text.begin(), end);
}

Autopilot::Autopilot(const AutopilotConfig& config) : config_(config), custom_mode_(kPositionMode) {
  validateConfig(config_);
  mode_history_.push_back({0.0, custom_mode_, false, "boot"});
}

mavlink::Heartbeat Autopilot::heartbeat() const {
  mavlink::Heartbeat h;
  h.type = px4::kTypeQuadrotor;
  h.autopilot = px4::kAutopilotPx4;
  h.base_mode = px4::kModeFlagCustomModeEnabled | (armed_ ? px4::kModeFlagSafetyArmed : 0);
  h.custom_mode = custom_mode_;
  h.system_status = failsafe_ ? px4::kStateCritical : armed_ ? px4::kStateActive : px4::kStateStandby;
  return h;
}

void Autopilot::changeMode(std::uint32_t custom_mode, bool armed, const char* cause, double now_s) {
  if (custom_mode == custom_mode_ && armed == armed_) return;
  if (custom_mode == kOffboardMode && custom_mode_ != kOffboardMode) offboard_entered_s_ = now_s;
  if (custom_mode != kHoldMode) failsafe_ = false;
  custom_mode_ = custom_mode;
  armed_ = armed;
  mode_history_.push_back({now_s, custom_mode_, armed_, cause});
}

void Autopilot::report(std::uint8_t severity, const std::string& text, double now_s) {
  outbox_.push_back(statustext(severity, text));
  status_reports_.push_back({now_s, severity, text});
}

void Autopilot::ack(std::uint16_t command, px4::CommandResult result, std::uint8_t to_system, std::uint8_t to_component) {
  mavlink::CommandAck a;
  a.command = command;
  a.result = static_cast<std::uint8_t>(result);
  a.target_system = to_system;
  a.target_component = to_component;
  outbox_.push_back(a);
}

bool Autopilot::setpointsStreamed(double now_s) const {
  return stream_start_s_ && last_setpoint_s_ && now_s - *last_setpoint_s_ <= config_.offboard_loss_timeout_s &&
         now_s - *stream_start_s_ >= config_.offboard_stream_before_arming_s;
}

px4::CommandResult Autopilot::arm(bool force, const char* cause, double now_s) {
  if (armed_) return px4::CommandResult::kAccepted;
  if (!force && now_s < config_.arming_refused_after_boot_s) {
    report(px4::kSeverityCritical, "Preflight Fail: heading estimate not stable", now_s);
    return px4::CommandResult::kTemporarilyRejected;
  }
  if (!force && offboard() && !setpointsStreamed(now_s)) {
    report(px4::kSeverityCritical, "Arming denied: no offboard setpoints streaming", now_s);
    return px4::CommandResult::kDenied;
  }
  changeMode(custom_mode_, true, cause, now_s);
  landed_ = false;
  on_deck_low_thrust_since_s_.reset();
  report(px4::kSeverityInfo, "Armed by external command", now_s);
  return px4::CommandResult::kAccepted;
}

px4::CommandResult Autopilot::disarm(bool force, const char* cause, double now_s) {
  if (!armed_) return px4::CommandResult::kAccepted;
  if (!force && !landed_) {
    report(px4::kSeverityCritical, "Disarming denied: not landed", now_s);
    return px4::CommandResult::kDenied;
  }
  changeMode(custom_mode_ == kOffboardMode || failsafe_ ? kPositionMode : custom_mode_, false, cause, now_s);
  report(px4::kSeverityInfo, "Disarmed by external command", now_s);
  return px4::CommandResult::kAccepted;
}

px4::CommandResult Autopilot::setMode(float base_mode, float main_mode, float sub_mode, const char* cause, double now_s) {
  if ((static_cast<int>(base_mode) & px4::kModeFlagCustomModeEnabled) == 0) return px4::CommandResult::kDenied;
  const int main = static_cast<int>(main_mode), sub = static_cast<int>(sub_mode);
  std::uint32_t mode = 0;
  if (main == static_cast<int>(px4::MainMode::kOffboard)) mode = kOffboardMode;
  else if (main == static_cast<int>(px4::MainMode::kPosition)) mode = kPositionMode;
  else if (main == static_cast<int>(px4::MainMode::kAltitude)) mode = px4::customMode(px4::MainMode::kAltitude);
  else if (main == static_cast<int>(px4::MainMode::kAuto) && sub == static_cast<int>(px4::AutoSubMode::kLoiter)) mode = kHoldMode;
  else {
    report(px4::kSeverityWarning, "vehicle-sim: mode " + std::to_string(main) + "." + std::to_string(sub) + " not emulated", now_s);
    return px4::CommandResult::kUnsupported;
  }
  if (mode != custom_mode_) report(px4::kSeverityInfo, "Switched to " + px4::modeName(mode), now_s);
  changeMode(mode, armed_, cause, now_s);
  return px4::CommandResult::kAccepted;
}

void Autopilot::command(const mavlink::CommandLong& c, std::uint8_t from_system, std::uint8_t from_component, double now_s) {
  ReceivedCommand record{now_s, from_system, from_component, c, false, 0};
  record.addressed = c.target_system == kSystemId && (c.target_component == px4::kAutopilotComponent || c.target_component == 0);
  if (!record.addressed) {
    commands_.push_back(record);
    return;
  }
  px4::CommandResult result = px4::CommandResult::kUnsupported;
  int acks = 1;
  if (c.command == px4::kCommandDoSetMode) {
    const std::uint32_t before = custom_mode_;
    result = setMode(c.param1, c.param2, c.param3, "command", now_s);
    if (result == px4::CommandResult::kAccepted && config_.ack_mode_change_twice && custom_mode_ != before) acks = 2;
  } else if (c.command == px4::kCommandComponentArmDisarm) {
    if (c.param1 == 1.0f) result = arm(isForce(c.param2), "command", now_s);
    else if (c.param1 == 0.0f) result = disarm(isForce(c.param2), "command", now_s);
    else result = px4::CommandResult::kDenied;
  }
  record.result = static_cast<std::uint8_t>(result);
  commands_.push_back(record);
  for (int i = 0; i < acks; ++i) ack(c.command, result, from_system, from_component);
}

void Autopilot::setpoint(const mavlink::SetAttitudeTarget& s, double now_s) {
  ++setpoints_received_;
  if (!last_setpoint_s_ || now_s - *last_setpoint_s_ > config_.offboard_loss_timeout_s) stream_start_s_ = now_s;
  last_setpoint_s_ = now_s;
  newest_setpoint_ = s;
  setpoints_obeyed_ += obeysSetpoints();
}

void Autopilot::missionComputerHeartbeat(double now_s) {
  if (obc_lost_) report(px4::kSeverityInfo, "Onboard computer regained", now_s);
  obc_lost_ = false;
  last_obc_heartbeat_s_ = now_s;
}

void Autopilot::landDetector(bool on_deck, double thrust_fraction_of_hover, double now_s) {
  if (!armed_) {
    on_deck_low_thrust_since_s_.reset();
    return;
  }
  if (!on_deck || thrust_fraction_of_hover > config_.land_thrust_fraction) {
    on_deck_low_thrust_since_s_.reset();
    landed_ = false;
    return;
  }
  if (!on_deck_low_thrust_since_s_) on_deck_low_thrust_since_s_ = now_s;
  if (!landed_ && now_s - *on_deck_low_thrust_since_s_ >= config_.land_detect_s) {
    landed_ = true;
    report(px4::kSeverityInfo, "Landing detected", now_s);
  }
}

void Autopilot::tick(double now_s) {
  if (offboard()) {
    const double since = last_setpoint_s_ && *last_setpoint_s_ >= offboard_entered_s_ ? now_s - *last_setpoint_s_
                                                                                       : now_s - offboard_entered_s_;
    if (since > config_.offboard_loss_timeout_s) {
      failsafes_.push_back({now_s, since, armed_});
      if (armed_) {
        changeMode(kHoldMode, true, "failsafe", now_s);
        failsafe_ = true;
        report(px4::kSeverityCritical, "Failsafe activated: no offboard signal, holding", now_s);
      } else {
        changeMode(kPositionMode, false, "offboard-lost", now_s);
        report(px4::kSeverityWarning, "Offboard signal lost: back to position", now_s);
      }
    }
  }
  if (last_obc_heartbeat_s_ && !obc_lost_ && now_s - *last_obc_heartbeat_s_ > config_.obc_loss_timeout_s) {
    obc_lost_ = true;
    report(px4::kSeverityCritical, "Onboard computer lost", now_s);
  }
  if (config_.pilot_offboard_at_s >= 0.0 && !pilot_done_ && now_s >= config_.pilot_offboard_at_s &&
      (!pilot_last_try_s_ || now_s - *pilot_last_try_s_ >= kPilotRetry_s)) {
    pilot_last_try_s_ = now_s;
    if (!offboard()) setMode(px4::kModeFlagCustomModeEnabled, static_cast<float>(px4::MainMode::kOffboard), 0.0f, "pilot", now_s);
    if (offboard() && arm(false, "pilot", now_s) == px4::CommandResult::kAccepted) pilot_done_ = true;
  }
  if (!last_heartbeat_sent_s_ || now_s - *last_heartbeat_sent_s_ >= config_.heartbeat_period_s - 1e-9) {
    // On the period's grid, not from the late tick: the rate stays 1 / period.
    last_heartbeat_sent_s_ = last_heartbeat_sent_s_ ? std::max(*last_heartbeat_sent_s_ + config_.heartbeat_period_s,
                                                               now_s - config_.heartbeat_period_s)
                                                    : now_s;
    outbox_.push_back(heartbeat());
  }
}

std::vector<AutopilotMessage> Autopilot::takeMessages() {
  std::vector<AutopilotMessage> out(outbox_.begin(), outbox_.end());
  outbox_.clear();
  return out;
}

}  // namespace coni::vehicle_sim
