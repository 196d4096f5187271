#include "coni/runtime/mission.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "coni/px4/modes.hpp"

namespace coni::runtime {
namespace {

constexpr const char* kPhaseNames[] = {"waiting-for-inputs", "streaming", "switching-mode", "arming", "waiting-for-pilot",
                                       "going-to-start", "tracking", "landing", "minimum-thrust", "disarming", "done",
                                       "aborted"};
static_assert(std::size(kPhaseNames) == static_cast<std::size_t>(Phase::kCount));
constexpr const char* kAbortNames[] = {"none", "signal", "no-inputs", "stale-relative-state", "stale-target-imu",
                                       "non-finite-relative-state", "non-finite-target-imu", "autopilot-lost",
                                       "estimator-diverged", "non-finite-command", "geofence", "left-offboard",
                                       "mode-switch-refused", "arming-refused", "no-pilot", "start-not-reached",
                                       "no-touchdown", "disarm-refused"};
static_assert(std::size(kAbortNames) == static_cast<std::size_t>(AbortReason::kCount));

mavlink::Statustext statustext(std::uint8_t severity, const char* a, const char* b = nullptr) {
  mavlink::Statustext text;
  text.severity = severity;
  std::size_t n = 0;
  for (const char* part : {"coni: ", a, b}) {
    if (part == nullptr) continue;
    for (const char* c = part; *c != '\0' && n < text.text.size(); ++c) text.text[n++] = *c == '-' && part != a ? ' ' : *c;
  }
  return text;
}

}  // namespace

const char* phaseName(Phase phase) {
  const auto i = static_cast<std::size_t>(phase);
  return i < std::size(kPhaseNames) ? kPhaseNames[i] : "unknown";
}
const char* abortReasonName(AbortReason reason) {
  const auto i = static_cast<std::size_t>(reason);
  return i < std::size(kAbortNames) ? kAbortNames[i] : "unknown";
}

Mission::Mission(const MissionSetup& setup, const RuntimeConfig& config) : setup_(setup), config_(config) {
  validateConfig(config_);
  if (!(setup_.track_duration_s >= 0.0) || !setup_.start_N_m.allFinite() || !setup_.end_N_m.allFinite())
    throw std::invalid_argument("Mission: a finite start, end and duration >= 0");
  transitions_.reserve(kMaxTransitions);
}

double Mission::transferDuration_s() const {
  return (setup_.start_N_m - transfer_from_N_m_).norm() / config_.mission.transfer_speed_mps;
}

double Mission::landingDuration_s() const { return setup_.end_N_m.norm() / config_.mission.landing_speed_mps; }

bool Mission::flying() const {
  return phase_ == Phase::kGoingToStart || phase_ == Phase::kTracking || phase_ == Phase::kLanding;
}

void Mission::enter(Phase to, double now_s, AbortReason reason) {
  const Transition transition{now_s, phase_, to, reason};
  if (transitions_.size() < kMaxTransitions) transitions_.push_back(transition);
  actions_.transition = transition;
  if (to == Phase::kAborted) {
    reason_ = reason;
    signals_at_abort_ = stop_signals_;
    actions_.text = statustext(px4::kSeverityCritical, "abort: ", abortReasonName(reason));
  } else {
    actions_.text = statustext(px4::kSeverityInfo, phaseName(to));
  }
  phase_ = to;
  phase_start_s_ = now_s;
  pending_command_ = 0;
  last_sent_s_.reset();
  ack_result_.reset();
  settle_since_s_.reset();
  if (to == Phase::kTracking) tracking_start_s_ = now_s;
  if (to == Phase::kLanding) landing_start_s_ = now_s;
}

void Mission::commandDue(const mavlink::CommandLong& command, double now_s) {
  bool due = pending_command_ != command.command || !last_sent_s_;
  if (!due) {
    const bool refused = ack_result_ && *ack_result_ != static_cast<std::uint8_t>(px4::CommandResult::kAccepted) &&
                         *ack_result_ != static_cast<std::uint8_t>(px4::CommandResult::kInProgress);
    const bool silent = !ack_result_;
    // Sent again after a refusal (PX4 refuses arming for seconds after boot) or silence; an
    // accepted command waits for the HEARTBEAT to show it.
    due = (refused || silent) && now_s - *last_sent_s_ >= config_.mission.command_retry_s;
  }
  if (!due) return;
  pending_command_ = command.command;
  last_sent_s_ = now_s;
  ack_result_.reset();
  actions_.command = command;
  ++commands_sent_;
}

void Mission::onCommandAck(const mavlink::CommandAck& ack, double now_s) {
  if (pending_command_ == 0 || ack.command != pending_command_) return;
  ack_result_ = ack.result;
  ack_s_ = now_s;
}

bool Mission::checkTouchdown(const MissionInputs& in) {
  const double height = in.p_N_m.z();
  const double speed = in.v_N_mps.norm();
  if (!(height <= config_.mission.touchdown_height_m && speed <= setup_.touchdown_max_speed_mps)) return false;
  touchdown_.reached = true;
  touchdown_.t_s = in.now_s;
  touchdown_.height_m = height;
  touchdown_.horizontal_m = in.p_N_m.head<2>().norm();
  touchdown_.speed_mps = speed;
  touchdown_.on_pad = touchdown_.horizontal_m <= setup_.pad_radius_m;
  return true;
}

void Mission::guidance(double now_s) {
  actions_.guidance_time_s = 0.0;
  switch (phase_) {
    case Phase::kWaitingForInputs: case Phase::kDone: case Phase::kAborted: case Phase::kCount:
      actions_.guidance = Guidance::kNone;
      break;
    case Phase::kStreaming: case Phase::kSwitchingMode: case Phase::kArming: case Phase::kWaitingForPilot:
      // Where the vehicle is: a pilot may switch to OFFBOARD anywhere, and the stream must not
      // pull it towards a start metres away the instant it does.
      actions_.guidance = Guidance::kHoldHere;
      break;
    case Phase::kGoingToStart:
      actions_.guidance = Guidance::kToStart;
      break;
    case Phase::kTracking:
      actions_.guidance = Guidance::kReference;
      actions_.guidance_time_s = now_s - *tracking_start_s_;
      break;
    case Phase::kLanding:
      actions_.guidance = Guidance::kLanding;
      actions_.guidance_time_s = now_s - landing_start_s_;
      break;
    case Phase::kMinimumThrust: case Phase::kDisarming:
      actions_.guidance = Guidance::kMinimumThrust;
      break;
  }
  if (phase_ == Phase::kDone) {
    actions_.finished = true;
    actions_.exit_code = 0;
  } else if (phase_ == Phase::kAborted) {
    actions_.finished = linger_cut_ || now_s - phase_start_s_ >= config_.mission.abort_linger_s;
    actions_.exit_code = 1;
  }
}

const MissionActions& Mission::tick(const MissionInputs& in) {
  actions_ = MissionActions{};
  const double now = in.now_s;
  if (!started_) {
    started_ = true;
    started_s_ = now;
    phase_start_s_ = now;
  }
  stop_signals_ = in.stop_signals;
  const MissionTimings& timing = config_.mission;
  const double in_phase = now - phase_start_s_;

  if (phase_ == Phase::kAborted) {
    // A signal after the abort ends the linger at once.
    if (in.stop_signals > signals_at_abort_) linger_cut_ = true;
    guidance(now);
    return actions_;
  }
  if (phase_ == Phase::kDone) {
    guidance(now);
    return actions_;
  }

  // The aborts, in order of precedence: the operator, then what makes the inputs unusable,
  // then what the autopilot says, then the fence.
  const bool before_touchdown = phase_ != Phase::kWaitingForInputs && phase_ != Phase::kMinimumThrust && phase_ != Phase::kDisarming;
  const bool after_inputs = phase_ != Phase::kWaitingForInputs;
  std::optional<AbortReason> reason;
  if (in.stop_signals > 0) reason = AbortReason::kSignal;
  else if (after_inputs && before_touchdown && in.non_finite_relative) reason = AbortReason::kNonFiniteRelativeState;
  else if (after_inputs && before_touchdown && in.non_finite_imu) reason = AbortReason::kNonFiniteTargetImu;
  else if (before_touchdown && (!in.have_relative || now - in.relative_stamp_s > config_.stale.relative_state_s))
    reason = AbortReason::kStaleRelativeState;
  else if (before_touchdown && (!in.have_imu || now - in.imu_stamp_s > config_.stale.target_imu_s))
    reason = AbortReason::kStaleTargetImu;
  else if (after_inputs && (!in.have_heartbeat || now - in.heartbeat_arrival_s > config_.stale.autopilot_heartbeat_s))
    reason = AbortReason::kAutopilotLost;
  else if (flying() && !(in.armed && in.offboard))
    reason = AbortReason::kLeftOffboard;
  else if (after_inputs && (in.p_N_m.head<2>().norm() > config_.geofence.radius_m || in.p_N_m.z() > config_.geofence.max_height_m ||
                            in.p_N_m.z() < config_.geofence.min_height_m))
    reason = AbortReason::kGeofence;
  if (reason) {
    abort(*reason, now);
    guidance(now);
    return actions_;
  }

  const bool relative_fresh = in.have_relative && now - in.relative_stamp_s <= config_.stale.relative_state_s;
  const bool imu_fresh = in.have_imu && now - in.imu_stamp_s <= config_.stale.target_imu_s;
  switch (phase_) {
    case Phase::kWaitingForInputs:
      if (relative_fresh && imu_fresh && in.relative_clock_valid && in.imu_clock_valid && in.have_heartbeat &&
          now - in.heartbeat_arrival_s <= config_.stale.autopilot_heartbeat_s)
        enter(Phase::kStreaming, now);
      else if (in_phase > timing.wait_inputs_timeout_s)
        abort(AbortReason::kNoInputs, now);
      break;
    case Phase::kStreaming:
      if (in_phase >= timing.stream_before_switch_s) enter(setup_.arm ? Phase::kSwitchingMode : Phase::kWaitingForPilot, now);
      break;
    case Phase::kSwitchingMode:
      if (in.offboard) {
        enter(Phase::kArming, now);
      } else if (in_phase > timing.mode_switch_timeout_s) {
        abort(AbortReason::kModeSwitchRefused, now);
      } else {
        commandDue(px4::setOffboardModeCommand(setup_.autopilot_system), now);
      }
      break;
    case Phase::kArming:
      if (in.armed && in.offboard) {
        transfer_from_N_m_ = in.p_N_m;
        enter(Phase::kGoingToStart, now);
      } else if (!in.offboard) {
        // OFFBOARD was confirmed before arming began: a HEARTBEAT without it since is the pilot's or the failsafe's.
        abort(AbortReason::kLeftOffboard, now);
      } else if (in_phase > timing.arm_timeout_s) {
        abort(AbortReason::kArmingRefused, now);
      } else {
        commandDue(px4::armDisarmCommand(setup_.autopilot_system, true), now);
      }
      break;
    case Phase::kWaitingForPilot:
      if (in.armed && in.offboard) {
        transfer_from_N_m_ = in.p_N_m;
        enter(Phase::kGoingToStart, now);
      }
      else if (in_phase > timing.wait_pilot_timeout_s) abort(AbortReason::kNoPilot, now);
      break;
    case Phase::kGoingToStart: {
      const bool near = (in.p_N_m - setup_.start_N_m).norm() <= timing.start_tolerance_m && in.v_N_mps.norm() <= timing.start_speed_mps;
      if (!near) settle_since_s_.reset();
      else if (!settle_since_s_) settle_since_s_ = now;
      if (settle_since_s_ && now - *settle_since_s_ >= timing.start_settle_s) enter(Phase::kTracking, now);
      else if (in_phase > transferDuration_s() + timing.start_timeout_s) abort(AbortReason::kStartNotReached, now);
      break;
    }
    case Phase::kTracking:
      if (setup_.reference_lands) {
        // Only once the reference has reached the pad: before, a low measurement is noise or a
        // skid still above the deck, and cutting the thrust there drops the vehicle onto it.
        if (in_phase >= setup_.reference_end_s && checkTouchdown(in)) enter(Phase::kMinimumThrust, now);
        else if (in_phase > setup_.track_duration_s) abort(AbortReason::kNoTouchdown, now);
      } else if (in_phase >= setup_.track_duration_s) {
        enter(Phase::kLanding, now);
      }
      break;
    case Phase::kLanding:
      if (in_phase >= landingDuration_s() && checkTouchdown(in)) enter(Phase::kMinimumThrust, now);  // as above
      else if (in_phase > landingDuration_s() + timing.landing_timeout_margin_s) abort(AbortReason::kNoTouchdown, now);
      break;
    case Phase::kMinimumThrust:
      if (in.have_heartbeat && !in.armed) enter(Phase::kDone, now);  // PX4's land detector disarmed it
      else if (in_phase >= timing.min_thrust_hold_s) enter(setup_.arm ? Phase::kDisarming : Phase::kDone, now);
      break;
    case Phase::kDisarming:
      if (!in.armed) enter(Phase::kDone, now);
      else if (in_phase > timing.disarm_timeout_s) abort(AbortReason::kDisarmRefused, now);
      else commandDue(px4::armDisarmCommand(setup_.autopilot_system, false), now);
      break;
    case Phase::kDone: case Phase::kAborted: case Phase::kCount:
      break;
  }
  guidance(now);
  return actions_;
}

const MissionActions& Mission::checkStep(double now_s, const StepCheck& check) {
  actions_ = MissionActions{};
  const bool controller_flies = phase_ != Phase::kWaitingForInputs && phase_ != Phase::kMinimumThrust &&
                                phase_ != Phase::kDisarming && phase_ != Phase::kDone && phase_ != Phase::kAborted;
  if (controller_flies) {
    if (!check.command_finite) abort(AbortReason::kNonFiniteCommand, now_s);
    else if (check.diverging_resets >= config_.divergence.max_resets || check.x0_from_measurement_m > config_.divergence.max_x0_from_measurement_m ||
             !std::isfinite(check.x0_from_measurement_m))
      abort(AbortReason::kEstimatorDiverged, now_s);
    else if (check.fallback ? ++fallback_streak_ >= config_.divergence.max_fallback_steps : (fallback_streak_ = 0, false))
      abort(AbortReason::kEstimatorDiverged, now_s);
  }
  guidance(now_s);
  return actions_;
}

}  // namespace coni::runtime
