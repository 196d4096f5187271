#pragma once
// The subset of PX4 that coni's onboard runtime meets over MAVLink in offboard body-rate mode
// (docs/vehicle-sim.md), as a state machine without IO: times and decoded messages in, the
// messages PX4 would send out. Its clock is the autopilot's boot time in seconds (boot at 0).
//
// It starts disarmed in POSITION. DO_SET_MODE (176) and COMPONENT_ARM_DISARM (400) are ACKed
// (a mode change twice by default, as PX4 sometimes does); arming is refused (temporarily
// rejected, with "Preflight Fail: heading estimate not stable") for a while after boot, and in
// OFFBOARD until setpoints have streamed for a while; setpoints are obeyed only armed in
// OFFBOARD; without one for offboard_loss_timeout_s (PX4's COM_OF_LOSS_T) it leaves OFFBOARD
// into its failsafe (auto.loiter, a hold); disarming is refused until its land detector agrees
// (on the deck at low thrust for land_detect_s) unless forced (21196); the mission computer is
// reported lost after obc_loss_timeout_s (COM_OBC_LOSS_T) without its HEARTBEAT.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/mavlink/messages.hpp"
#include "coni/px4/modes.hpp"

namespace coni::vehicle_sim {

struct AutopilotConfig {
  double offboard_loss_timeout_s = 1.0;   // COM_OF_LOSS_T: no setpoint this long leaves OFFBOARD
  double arming_refused_after_boot_s = 2.0;  // "Preflight Fail" until then
  double offboard_stream_before_arming_s = 1.0;  // setpoints streaming this long before arming in OFFBOARD
  double land_detect_s = 3.0;             // on the deck at low thrust this long: landed (disarm allowed)
  double land_thrust_fraction = 0.3;      // low thrust: the setpoint's thrust at most this fraction of hover
  double obc_loss_timeout_s = 5.0;        // COM_OBC_LOSS_T: the mission computer lost
  double heartbeat_period_s = 1.0;        // HEARTBEAT's period
  bool ack_mode_change_twice = true;      // each accepted DO_SET_MODE ACKed twice, as PX4 sometimes does
  double pilot_offboard_at_s = -1.0;      // a pilot switches to OFFBOARD and arms at this boot time (< 0: never)
  void visit(ConfigVisitor& v);  // the fields with their ranges (validateConfig checks them)
};

// A message the autopilot sends (system 1, component 1).
using AutopilotMessage = std::variant<mavlink::Heartbeat, mavlink::CommandAck, mavlink::Statustext>;

// What happened, for the report.
struct ModeChange {
  double t_s = 0.0;
  std::uint32_t custom_mode = 0;
  bool armed = false;
  std::string cause;  // "boot", "command", "pilot", "failsafe", "offboard-lost", "land-detector"
};
struct ReceivedCommand {
  double t_s = 0.0;
  std::uint8_t from_system = 0, from_component = 0;
  mavlink::CommandLong command;
  bool addressed = false;    // to this autopilot (target system 1, component 1 or 0)
  std::uint8_t result = 0;   // MAV_RESULT of its ACK (when addressed)
};
struct FailsafeEvent {
  double t_s = 0.0;               // when it engaged
  double since_setpoint_s = 0.0;  // from the last setpoint (or from entering OFFBOARD, when none came)
  bool armed = false;
};
struct StatusReport {
  double t_s = 0.0;
  std::uint8_t severity = 0;
  std::string text;
};

class Autopilot {
 public:
  static constexpr std::uint8_t kSystemId = 1;

  // Throws InputError for an invalid config.
  explicit Autopilot(const AutopilotConfig& config);

  // A COMMAND_LONG received at now_s; ACKs it when it is addressed to this autopilot.
  void command(const mavlink::CommandLong& command, std::uint8_t from_system, std::uint8_t from_component, double now_s);
  // A SET_ATTITUDE_TARGET addressed to this autopilot, received at now_s.
  void setpoint(const mavlink::SetAttitudeTarget& setpoint, double now_s);
  // A HEARTBEAT of the mission computer (an onboard controller), received at now_s.
  void missionComputerHeartbeat(double now_s);
  // The land detector's inputs now: the vehicle on the deck, and the thrust applied as a
  // fraction of hover.
  void landDetector(bool on_deck, double thrust_fraction_of_hover, double now_s);
  // Timeouts, the pilot, and the HEARTBEAT when due. Call often (at least every 10 ms).
  void tick(double now_s);

  // The messages to send, oldest first; the queue is emptied.
  std::vector<AutopilotMessage> takeMessages();

  std::uint32_t customMode() const { return custom_mode_; }
  bool armed() const { return armed_; }
  bool offboard() const { return px4::mainModeOf(custom_mode_) == static_cast<std::uint8_t>(px4::MainMode::kOffboard); }
  bool obeysSetpoints() const { return armed_ && offboard(); }
  bool inFailsafe() const { return failsafe_; }
  bool landed() const { return landed_; }
  const std::optional<mavlink::SetAttitudeTarget>& newestSetpoint() const { return newest_setpoint_; }
  std::optional<double> lastSetpoint_s() const { return last_setpoint_s_; }
  mavlink::Heartbeat heartbeat() const;  // as it would be sent now

  const std::vector<ModeChange>& modeHistory() const { return mode_history_; }
  const std::vector<ReceivedCommand>& commands() const { return commands_; }
  const std::vector<FailsafeEvent>& failsafes() const { return failsafes_; }
  const std::vector<StatusReport>& statusReports() const { return status_reports_; }
  std::uint64_t setpointsReceived() const { return setpoints_received_; }
  std::uint64_t setpointsObeyed() const { return setpoints_obeyed_; }
  const AutopilotConfig& config() const { return config_; }

 private:
  void changeMode(std::uint32_t custom_mode, bool armed, const char* cause, double now_s);
  void report(std::uint8_t severity, const std::string& text, double now_s);
  void ack(std::uint16_t command, px4::CommandResult result, std::uint8_t to_system, std::uint8_t to_component);
  px4::CommandResult arm(bool force, const char* cause, double now_s);
  px4::CommandResult disarm(bool force, const char* cause, double now_s);
  px4::CommandResult setMode(float base_mode, float main_mode, float sub_mode, const char* cause, double now_s);
  bool setpointsStreamed(double now_s) const;

  AutopilotConfig config_;
  std::uint32_t custom_mode_;
  bool armed_ = false;
  bool failsafe_ = false;
  bool landed_ = true;  // boots on the ground
  std::optional<double> on_deck_low_thrust_since_s_;
  std::optional<mavlink::SetAttitudeTarget> newest_setpoint_;
  std::optional<double> last_setpoint_s_;
  std::optional<double> stream_start_s_;       // of the current unbroken setpoint stream
  double offboard_entered_s_ = 0.0;
  std::optional<double> last_obc_heartbeat_s_;
  bool obc_lost_ = false;
  std::optional<double> last_heartbeat_sent_s_;
  bool pilot_done_ = false;
  std::optional<double> pilot_last_try_s_;
  std::uint64_t setpoints_received_ = 0, setpoints_obeyed_ = 0;
  std::deque<AutopilotMessage> outbox_;
  std::vector<ModeChange> mode_history_;
  std::vector<ReceivedCommand> commands_;
  std::vector<FailsafeEvent> failsafes_;
  std::vector<StatusReport> status_reports_;
};

// A STATUSTEXT of `text` (cut at 50 characters) and its text back.
mavlink::Statustext statustext(std::uint8_t severity, const std::string& text);
std::string statustextText(const mavlink::Statustext& message);

}  // namespace coni::vehicle_sim
