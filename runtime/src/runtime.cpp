#include "coni/runtime/runtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "coni/link/endpoint.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/px4/modes.hpp"
#include "coni/px4/wire_frames.hpp"
#include "coni/runtime/guidance_windows.hpp"

namespace coni::runtime {
namespace {

double threadCpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A buffer of per-period figures, filled up to its capacity (reserved before the loop).
struct Record {
  std::vector<double> values;
  void add(double value, std::uint64_t& dropped) {
    if (values.size() < values.capacity()) values.push_back(value);
    else ++dropped;
  }
  Distribution distribution() {
    Distribution d;
    d.count = values.size();
    if (values.empty()) return d;
    std::sort(values.begin(), values.end());
    const auto at = [&](double q) { return values[static_cast<std::size_t>(std::floor(q * static_cast<double>(values.size() - 1)))]; };
    d.median = at(0.5);
    d.p99 = at(0.99);
    d.max = values.back();
    return d;
  }
};

void tryRealtime(const RuntimeConfig& config, RuntimeResult& result) {
  if (!config.realtime) {
    result.realtime_scheduling_note = result.memory_lock_note = "not tried (realtime: false)";
    return;
  }
  sched_param parameter{};
  parameter.sched_priority = config.realtime_priority;
  if (sched_setscheduler(0, SCHED_FIFO, &parameter) == 0) result.realtime_scheduling = true;
  else result.realtime_scheduling_note = std::string("sched_setscheduler(SCHED_FIFO): ") + std::strerror(errno);
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) result.memory_locked = true;
  else result.memory_lock_note = std::string("mlockall: ") + std::strerror(errno);
}

mavlink::Heartbeat ourHeartbeat(Phase phase) {
  mavlink::Heartbeat h;
  h.type = px4::kTypeOnboardController;
  h.autopilot = px4::kAutopilotInvalid;
  h.base_mode = 0;
  h.custom_mode = 0;
  h.system_status = phase == Phase::kAborted ? px4::kStateCritical
                    : phase == Phase::kWaitingForInputs || phase == Phase::kDone ? px4::kStateStandby
                                                                                   : px4::kStateActive;
  return h;
}

}  // namespace

double longestRun_s(const RuntimeConfig& config, const RuntimeSetup& setup) {
  const MissionTimings& m = config.mission;
  const double engage = setup.arm ? m.mode_switch_timeout_s + m.arm_timeout_s : m.wait_pilot_timeout_s;
  const double fence_m = std::hypot(config.geofence.radius_m, config.geofence.max_height_m);
  // The transfer to the start across the fence, then the descent from anywhere inside it.
  return m.wait_inputs_timeout_s + m.stream_before_switch_s + engage + 2.0 * fence_m / m.transfer_speed_mps + m.start_timeout_s +
         setup.track_duration_s +
         fence_m / m.landing_speed_mps + m.landing_timeout_margin_s + m.min_thrust_hold_s + m.disarm_timeout_s + m.abort_linger_s +
         10.0;
}

RuntimeResult runOnboard(const RuntimeSetup& setup, const std::atomic<int>& stop_signals,
                         const std::function<void(const RuntimeEvent&)>& on_event) {
  if (setup.reference == nullptr) throw std::invalid_argument("runOnboard: no reference");
  const RuntimeConfig& config = setup.config;
  validateConfig(config);
  validateConfig(setup.controller);
  const std::uint8_t own_system = static_cast<std::uint8_t>(config.systems.autopilot);
  const std::uint8_t autopilot = own_system;

  // Everything the loop touches is built here.
  link::Endpoint endpoint(setup.links, own_system, px4::kOnboardComputerComponent);
  InputMapper inputs(config, own_system, px4::kOnboardComputerComponent);
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(setup.controller, setup.vehicle);
  onboard::OnboardController controller(setup.controller, modelled, config.command_delay_s);
  const bool feedforward = controller.mpcController().config().feedforward;
  const mpc::ReferenceWindow& reference = *setup.reference;

  MissionSetup mission_setup;
  mission_setup.arm = setup.arm;
  mission_setup.autopilot_system = autopilot;
  mission_setup.start_N_m = reference.at(0.0, feedforward).p_N_m;
  mission_setup.end_N_m = reference.at(setup.track_duration_s, feedforward).p_N_m;
  mission_setup.track_duration_s = setup.track_duration_s;
  mission_setup.reference_lands = setup.reference_lands;
  mission_setup.reference_end_s = setup.reference_end_s;
  mission_setup.pad_radius_m = setup.pad_radius_m;
  mission_setup.touchdown_max_speed_mps = setup.touchdown_max_speed_mps;
  Mission mission(mission_setup, config);

  StraightLineWindow hold_window(config.mission.transfer_speed_mps);  // from = to: held
  StraightLineWindow start_window(config.mission.transfer_speed_mps);
  ShiftedWindow tracking_window(reference);
  StraightLineWindow descent_window(config.mission.landing_speed_mps);

  RuntimeResult result;
  const auto capacity = static_cast<std::size_t>(std::ceil(longestRun_s(config, setup) / config.control_period_s));
  Record latency, cpu, step_time;
  latency.values.reserve(capacity);
  cpu.values.reserve(capacity);
  step_time.values.reserve(capacity);
  if (setup.keep_log) result.log.reserve(capacity);
  result.statustexts.reserve(RuntimeResult::kMaxTexts);
  std::optional<mavlink::Heartbeat> autopilot_state;  // the last HEARTBEAT's armed flag and mode, for kAutopilotState
  tryRealtime(config, result);

  RuntimeEvent event;
  const auto emit = [&](RuntimeEventKind kind, double t_s) {
    event.kind = kind;
    event.t_s = t_s;
    if (on_event) on_event(event);
  };
  const auto send = [&](const auto& message) {
    if (!endpoint.send(message)) ++result.send_failures;
  };

  const double t0 = link::monotonicNow_s();
  const double period = config.control_period_s;
  double deadline = t0 + period;
  double next_heartbeat = t0;
  double input_time_s = 0.0;  // CPU wall time handling inputs in the current period
  double cpu_mark = threadCpu_s();
  long diverging_resets = 0, last_resets = 0;
  double error_sum = 0.0;

  // The mission's side effects: a transition's STATUSTEXT, a command, the events.
  const auto act = [&](const MissionActions& actions) {
    if (actions.transition) {
      if (actions.text) {
        send(*actions.text);
        ++result.statustexts_sent;
      }
      event.transition = *actions.transition;
      event.transition.t_s -= t0;
      if (actions.transition->to == Phase::kTracking) tracking_window.setOrigin(actions.transition->t_s);
      if (actions.transition->to == Phase::kGoingToStart)
        start_window.begin(mission.transferFrom(), mission_setup.start_N_m, actions.transition->t_s);
      if (actions.transition->to == Phase::kLanding)
        descent_window.begin(mission_setup.end_N_m, Eigen::Vector3d::Zero(), actions.transition->t_s);
      emit(RuntimeEventKind::kTransition, actions.transition->t_s - t0);
    }
    if (actions.command) {
      send(*actions.command);
      ++result.commands_sent;
      event.command = *actions.command;
      emit(RuntimeEventKind::kCommandSent, link::monotonicNow_s() - t0);
    }
  };

  const auto onFrame = [&](const mavlink::Frame& frame, std::size_t, double arrival_s) {
    const auto start = std::chrono::steady_clock::now();
    const InputEvent input = inputs.handle(frame, arrival_s);
    switch (input.kind) {
      case InputKind::kRelativeState: {
        const StampedRelativeState& m = *inputs.relativeState();
        controller.addMeasurement(m.stamp_s, m.arrival_s, m.state);
        break;
      }
      case InputKind::kTargetImu:
        if (controller.usesImuSamples()) {
          const StampedImu& s = *inputs.targetImu();
          controller.addImu(s.stamp_s, s.arrival_s, s.raw);
        }
        break;
      case InputKind::kTimesync:
        if (input.timesync_answer) send(*input.timesync_answer);
        break;
      case InputKind::kCommandAck:
        mission.onCommandAck(inputs.lastAck(), arrival_s);
        event.ack = inputs.lastAck();
        emit(RuntimeEventKind::kCommandAck, arrival_s - t0);
        break;
      case InputKind::kStatustext: {
        event.text = inputs.lastStatustext();
        event.system_id = inputs.lastStatustextSystem();
        if (result.statustexts.size() < result.statustexts.capacity()) {
          ReceivedText kept;
          kept.t_s = arrival_s - t0;
          kept.system_id = event.system_id;
          kept.severity = event.text.severity;
          std::copy(event.text.text.begin(), event.text.text.end(), kept.text.begin());
          result.statustexts.push_back(kept);
        }
        emit(RuntimeEventKind::kStatustext, arrival_s - t0);
        break;
      }
      case InputKind::kHeartbeat: {
        const mavlink::Heartbeat& h = *inputs.heartbeat();
        if (!autopilot_state || px4::isArmed(h) != px4::isArmed(*autopilot_state) || h.custom_mode != autopilot_state->custom_mode ||
            px4::isOffboard(h) != px4::isOffboard(*autopilot_state)) {
          autopilot_state = h;
          event.armed = px4::isArmed(h);
          event.custom_mode = h.custom_mode;
          emit(RuntimeEventKind::kAutopilotState, arrival_s - t0);
        }
        break;
      }
      default:
        break;
    }
    input_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  emit(RuntimeEventKind::kLoopStarted, 0.0);
  MissionInputs in;
  onboard::OnboardStepInfo info;
  for (;;) {
    // Inputs as they arrive, until the deadline.
    for (;;) {
      endpoint.poll(onFrame);
      if (link::monotonicNow_s() >= deadline) break;
      endpoint.waitReadable(deadline);
    }
    const double now = link::monotonicNow_s();

    // The periodic sends.
    if (now >= next_heartbeat) {
      send(ourHeartbeat(mission.phase()));
      ++result.heartbeats_sent;
      next_heartbeat += config.heartbeat_period_s;
      if (next_heartbeat <= now) next_heartbeat = now + config.heartbeat_period_s;
    }
    if (const std::optional<mavlink::Timesync> request = inputs.timesync().request(now, autopilot, px4::kAutopilotComponent))
      send(*request);

    // The mission on the newest inputs.
    in.now_s = now;
    in.stop_signals = stop_signals.load(std::memory_order_relaxed);
    const auto& relative = inputs.relativeState();
    const auto& imu = inputs.targetImu();
    in.have_relative = relative.has_value();
    if (relative) {
      in.relative_stamp_s = relative->stamp_s;
      in.p_N_m = relative->state.p_N_m;
      in.v_N_mps = relative->state.v_N_mps;
    }
    in.relative_clock_valid = inputs.relativeClock().valid();
    in.have_imu = imu.has_value();
    if (imu) in.imu_stamp_s = imu->stamp_s;
    in.imu_clock_valid = inputs.imuClock().valid();
    in.non_finite_relative = inputs.takeNonFiniteRelative();
    in.non_finite_imu = inputs.takeNonFiniteImu();
    in.have_heartbeat = inputs.heartbeat().has_value();
    if (in.have_heartbeat) {
      in.heartbeat_arrival_s = inputs.heartbeatArrival_s();
      in.armed = px4::isArmed(*inputs.heartbeat());
      in.offboard = px4::isOffboard(*inputs.heartbeat());
    }
    const MissionActions& actions = mission.tick(in);
    act(actions);
    bool finished = actions.finished;
    const int exit_code = actions.exit_code;
    Guidance guidance = actions.guidance;

    mpc::Command command{0.0, Eigen::Vector3d::Zero()};  // minimum thrust
    mpc::StageReference reference_now;
    bool stepped = false;
    double error_m = std::numeric_limits<double>::quiet_NaN(), x0_error_m = error_m, step_us = 0.0;
    if (guidance != Guidance::kNone && guidance != Guidance::kMinimumThrust && relative) {
      if (guidance == Guidance::kHoldHere) hold_window.begin(relative->state.p_N_m, relative->state.p_N_m, now);
      const mpc::ReferenceWindow& window = guidance == Guidance::kHoldHere    ? static_cast<const mpc::ReferenceWindow&>(hold_window)
                                           : guidance == Guidance::kToStart   ? static_cast<const mpc::ReferenceWindow&>(start_window)
                                           : guidance == Guidance::kReference ? static_cast<const mpc::ReferenceWindow&>(tracking_window)
                                                                              : static_cast<const mpc::ReferenceWindow&>(descent_window);
      const auto step_start = std::chrono::steady_clock::now();
      info = onboard::OnboardStepInfo{};
      command = controller.step(now, relative->state, inputs.filteredImu(), window, info);
      step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - step_start).count();
      step_time.add(step_us, result.records_dropped);
      stepped = true;
      ++result.steps;
      if (const estimation::EstimatorCounts* counts = controller.estimatorCounts()) {
        if (counts->resets > last_resets &&
            (counts->last_reset == estimation::ResetReason::kDiverged || counts->last_reset == estimation::ResetReason::kNonFinite))
          diverging_resets += counts->resets - last_resets;
        last_resets = counts->resets;
      }
      StepCheck check;
      check.command_finite = command.toVector().allFinite();
      check.fallback = info.solve.fallback;
      check.diverging_resets = diverging_resets;
      check.x0_from_measurement_m = (info.x0.p_N_m - relative->state.p_N_m).norm();
      const MissionActions& after = mission.checkStep(now, check);
      act(after);
      if (after.transition) {
        guidance = after.guidance;  // an abort: nothing is streamed
        finished = finished || after.finished;
      }
      reference_now = window.at(now, feedforward);
      error_m = (relative->state.p_N_m - reference_now.p_N_m).norm();
      x0_error_m = (info.x0.p_N_m - controller.references().front().p_N_m).norm();
      if (guidance == Guidance::kReference) {
        ++result.tracking_steps;
        error_sum += error_m;
        result.max_error_m = std::max(result.max_error_m, error_m);
      }
    }
    if (guidance != Guidance::kNone && (guidance == Guidance::kMinimumThrust || stepped)) {
      const auto time_boot_ms = static_cast<std::uint32_t>(std::llround((now - t0) * 1e3));
      send(px4::setpointFromCommand(command, setup.vehicle.hover_throttle, time_boot_ms, autopilot, px4::kAutopilotComponent));
      const double sent = link::monotonicNow_s();
      ++result.setpoints_sent;
      double newest_arrival = relative ? relative->arrival_s : -1e300;
      if (imu) newest_arrival = std::max(newest_arrival, imu->arrival_s);
      if (relative || imu) latency.add((sent - newest_arrival) * 1e6, result.records_dropped);
      if (setup.keep_log) {
        if (result.log.size() < result.log.capacity()) {
          sim::FlightLogRow row;
          row.t_s = now - t0;
          if (relative) {
            row.estimate = stepped ? info.x0 : relative->state;
            row.measured_p_N_m = relative->state.p_N_m;
          }
          row.imu = stepped ? info.frame : inputs.filteredImu();
          row.reference = reference_now;
          row.command = command;
          if (stepped) row.info = info.solve;
          row.error_m = error_m;
          row.x0_error_m = x0_error_m;
          row.input_time_us = input_time_s * 1e6;
          row.step_time_us = step_us;
          row.estimate_stamp_s = (stepped && info.from_estimator ? info.state_time_s : relative ? relative->stamp_s : now) - t0;
          row.command_delay_s = config.command_delay_s;
          if (stepped) sim::logEstimatorBias(info, controller.config(), row);  // else NaN: no step, no estimate used
          result.log.push_back(row);
        } else {
          ++result.records_dropped;
        }
      }
    }
    input_time_s = 0.0;

    // The period's end: its CPU time, an overrun when it ran past the next deadline.
    const double cpu_now = threadCpu_s();
    cpu.add((cpu_now - cpu_mark) * 1e6, result.records_dropped);
    cpu_mark = cpu_now;
    if (finished) {
      result.exit_code = exit_code;
      break;
    }
    deadline += period;
    const double end = link::monotonicNow_s();
    if (end > deadline) {
      ++result.overruns;
      // The missed deadlines are skipped, not caught up in a burst.
      deadline += std::ceil((end - deadline) / period) * period;
    }
  }
  const double t_end = link::monotonicNow_s();
  emit(RuntimeEventKind::kLoopEnded, t_end - t0);

  result.phase = mission.phase();
  result.reason = mission.abortReason();
  result.duration_s = t_end - t0;
  for (Transition transition : mission.transitions()) {
    transition.t_s -= t0;
    result.transitions.push_back(transition);
  }
  result.touchdown = mission.touchdown();
  if (result.touchdown.reached) result.touchdown.t_s -= t0;
  if (mission.trackingStart_s()) result.tracking_start_s = *mission.trackingStart_s() - t0;
  result.counts = inputs.counts();
  for (std::size_t i = 0; i < endpoint.linkCount(); ++i)
    result.links.push_back({endpoint.link(i).url().text, endpoint.parserStats(i), endpoint.link(i).counters()});
  result.timesync = inputs.timesync().stats();
  result.timesync_converged = inputs.timesync().converged();
  result.timesync_offset_s = inputs.timesync().offset_s();
  result.timesync_rtt_s = inputs.timesync().rtt_s();
  result.relative_offset_s = inputs.relativeClock().offset_s();
  result.imu_offset_s = inputs.imuClock().offset_s();
  result.relative_clock_resets = inputs.relativeClock().resets();
  result.imu_clock_resets = inputs.imuClock().resets();
  result.latency_us = latency.distribution();
  result.cpu_us = cpu.distribution();
  result.step_us = step_time.distribution();
  result.mean_error_m = result.tracking_steps > 0 ? error_sum / static_cast<double>(result.tracking_steps) : 0.0;
  return result;
}

}  // namespace coni::runtime
