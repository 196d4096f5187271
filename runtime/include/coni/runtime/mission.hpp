#pragma once
// The mission of `coni onboard` (docs/onboard-runtime.md) as a state machine without I/O: time
// and decoded inputs in, actions out (the command to send, the STATUSTEXT of a transition,
// whether and what to stream). Phases:
//
//   waiting-for-inputs -> streaming -> [--arm: switching-mode -> arming | waiting-for-pilot]
//     -> going-to-start -> tracking -> [landing] -> minimum-thrust -> [--arm: disarming] -> done
//
// and from any phase before done, aborted. Every abort has the one reaction: the setpoint stream
// stops at once (PX4's offboard-loss failsafe takes over within COM_OF_LOSS_T), the heartbeat
// goes on for abort_linger_s, a STATUSTEXT CRITICAL `coni: abort: REASON` is sent, no mode or
// disarm command is sent, and the run exits 1. An arm, disarm or mode command comes only from
// switching-mode, arming and disarming, which only --arm reaches.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "coni/mavlink/messages.hpp"
#include "coni/runtime/runtime_config.hpp"

namespace coni::runtime {

enum class Phase {
  kWaitingForInputs, kStreaming, kSwitchingMode, kArming, kWaitingForPilot, kGoingToStart, kTracking, kLanding,
  kMinimumThrust, kDisarming, kDone, kAborted, kCount
};
const char* phaseName(Phase phase);  // "waiting-for-inputs", ..., "tracking", ...

enum class AbortReason {
  kNone, kSignal, kNoInputs, kStaleRelativeState, kStaleTargetImu, kNonFiniteRelativeState, kNonFiniteTargetImu,
  kAutopilotLost, kEstimatorDiverged, kNonFiniteCommand, kGeofence, kLeftOffboard, kModeSwitchRefused, kArmingRefused,
  kNoPilot, kStartNotReached, kNoTouchdown, kDisarmRefused, kCount
};
const char* abortReasonName(AbortReason reason);  // "stale-relative-state", ...; the STATUSTEXT has spaces for '-'

// What the stream carries while it runs.
enum class Guidance {
  kNone,           // not streaming
  kHoldHere,       // the controller, holding where the vehicle is (the newest relative state), before it engages
  kToStart,        // the controller on a straight line from where it engaged to the reference's start, then there
  kReference,      // the controller on the reference, at reference time now - tracking start
  kLanding,        // the controller on the straight descent to the pad, at time now - landing start
  kMinimumThrust,  // thrust 0, rates 0: on the deck, for the land detector
};

struct MissionSetup {
  bool arm = false;                                       // --arm: coni switches mode, arms and disarms
  std::uint8_t autopilot_system = 1;
  Eigen::Vector3d start_N_m = Eigen::Vector3d::Zero();  // the reference's start (the point of --point)
  Eigen::Vector3d end_N_m = Eigen::Vector3d::Zero();    // the reference's point when tracking ends
  double track_duration_s = 20.0;                         // tracking's length (the reference's time)
  bool reference_lands = false;                           // the reference ends on the pad: no descent after it
  double reference_end_s = 0.0;                           // its last sample: the guidance has reached the pad
  double pad_radius_m = 0.25;                             // the simulator's flight rules (sim::FlightOptions)
  double touchdown_max_speed_mps = 1.0;                   // ditto
};

// The newest of each input at a tick. Ages are from the stamps mapped onto the monotonic clock.
struct MissionInputs {
  double now_s = 0.0;
  int stop_signals = 0;  // SIGINT / SIGTERM received so far: the first aborts, one more ends an abort's linger
  bool have_relative = false, relative_clock_valid = false;
  double relative_stamp_s = 0.0;
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero(), v_N_mps = Eigen::Vector3d::Zero();
  bool have_imu = false, imu_clock_valid = false;
  double imu_stamp_s = 0.0;
  bool non_finite_relative = false, non_finite_imu = false;  // one arrived since the last tick
  bool have_heartbeat = false;
  double heartbeat_arrival_s = 0.0;
  bool armed = false, offboard = false;  // the newest autopilot HEARTBEAT's
};

// The controller step's outcome, for the divergence rule and the command's check.
struct StepCheck {
  bool command_finite = true;
  bool fallback = false;
  long diverging_resets = 0;              // the estimator's resets for divergence or a non-finite state so far
  double x0_from_measurement_m = 0.0;
};

struct Transition {
  double t_s = 0.0;
  Phase from = Phase::kWaitingForInputs, to = Phase::kWaitingForInputs;
  AbortReason reason = AbortReason::kNone;
};

struct Touchdown {
  bool reached = false;
  double t_s = 0.0, height_m = 0.0, horizontal_m = 0.0, speed_mps = 0.0;
  bool on_pad = false;
};

struct MissionActions {
  std::optional<Transition> transition;     // at most one a call
  std::optional<mavlink::Statustext> text;  // with it
  std::optional<mavlink::CommandLong> command;
  Guidance guidance = Guidance::kNone;
  double guidance_time_s = 0.0;  // the reference's (or descent's) time
  bool finished = false;         // the run ends now, with exit_code
  int exit_code = 0;
};

class Mission {
 public:
  static constexpr std::size_t kMaxTransitions = 64;  // reserved: recording one never allocates
  Mission(const MissionSetup& setup, const RuntimeConfig& config);

  // Each control tick, before the step.
  const MissionActions& tick(const MissionInputs& in);
  // Right after the step that tick's guidance asked for; may abort (then nothing is streamed).
  const MissionActions& checkStep(double now_s, const StepCheck& check);
  // A COMMAND_ACK from the autopilot.
  void onCommandAck(const mavlink::CommandAck& ack, double now_s);

  Phase phase() const { return phase_; }
  AbortReason abortReason() const { return reason_; }
  const std::vector<Transition>& transitions() const { return transitions_; }
  const Touchdown& touchdown() const { return touchdown_; }
  std::optional<double> trackingStart_s() const { return tracking_start_s_; }
  const MissionSetup& setup() const { return setup_; }
  double landingDuration_s() const;  // the descent's, from end_N_m to the pad
  // Going to start: where the vehicle was when it engaged, and the transfer's length in time.
  const Eigen::Vector3d& transferFrom() const { return transfer_from_N_m_; }
  double transferDuration_s() const;
  std::uint64_t commandsSent() const { return commands_sent_; }

 private:
  void enter(Phase to, double now_s, AbortReason reason = AbortReason::kNone);
  void abort(AbortReason reason, double now_s) { enter(Phase::kAborted, now_s, reason); }
  bool flying() const;  // between going-to-start and landing: offboard and armed must hold
  void guidance(double now_s);
  // Sends `command` now when it is due: on entry, after a refusal or silence of command_retry_s.
  void commandDue(const mavlink::CommandLong& command, double now_s);
  bool checkTouchdown(const MissionInputs& in);

  MissionSetup setup_;
  RuntimeConfig config_;
  Phase phase_ = Phase::kWaitingForInputs;
  AbortReason reason_ = AbortReason::kNone;
  double started_s_ = 0.0, phase_start_s_ = 0.0;
  bool started_ = false;
  std::optional<double> tracking_start_s_;
  double landing_start_s_ = 0.0;
  std::optional<double> settle_since_s_;
  Eigen::Vector3d transfer_from_N_m_ = Eigen::Vector3d::Zero();
  // The pending command's state: when last sent, its newest ACK.
  std::uint16_t pending_command_ = 0;
  std::optional<double> last_sent_s_;
  std::optional<std::uint8_t> ack_result_;
  double ack_s_ = 0.0;
  std::uint64_t commands_sent_ = 0;
  int fallback_streak_ = 0;
  int signals_at_abort_ = 0;
  bool linger_cut_ = false;
  int stop_signals_ = 0;  // as of the last tick
  Touchdown touchdown_;
  std::vector<Transition> transitions_;
  MissionActions actions_;
};

}  // namespace coni::runtime
