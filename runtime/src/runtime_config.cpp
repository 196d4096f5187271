#include "coni/runtime/runtime_config.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "coni/common/error.hpp"

namespace coni::runtime {
namespace {

// What the runtime's durations and distances allow: a positive time or length, or none at all.
constexpr Range kPositive = Range::above(0.0);
constexpr Range kNonNegative = Range::atLeast(0.0);
constexpr Range kSystemId = Range::closed(1, 255);  // a MAVLink system id

}  // namespace

void SystemIds::visit(ConfigVisitor& v) {
  v.field("autopilot", autopilot, "the autopilot's system id (PX4, component 1); coni sends as it, component 191", kSystemId);
  v.field("target", target, "the target vehicle's system id: its HIGHRES_IMU", kSystemId);
  v.field("localisation", localisation, "the relative localisation's system id: its body-FRD ODOMETRY", kSystemId);
}
// Each id's range is declared with it; the rule here is between them: the three differ.
void SystemIds::validate() const {
  const auto differ = [](int id, const char* field, int other, const char* other_field) {
    if (id == other)
      throw InputError(std::string(field) + ": must differ from " + other_field + " (" + std::to_string(other) + "), got " +
                       std::to_string(id));
  };
  differ(target, "target", autopilot, "autopilot");
  differ(localisation, "localisation", autopilot, "autopilot");
  differ(localisation, "localisation", target, "target");
}

void StaleLimits::visit(ConfigVisitor& v) {
  v.field("relative_state_s", relative_state_s, "abort when the newest relative state describes a time older than this (s)", kPositive);
  v.field("target_imu_s", target_imu_s, "abort when the newest target IMU sample is older than this (s)", kPositive);
  v.field("autopilot_heartbeat_s", autopilot_heartbeat_s, "abort when no autopilot HEARTBEAT arrived for this long (s)", kPositive);
}

void Geofence::visit(ConfigVisitor& v) {
  v.field("radius_m", radius_m, "abort beyond this horizontal distance from the pad's vertical axis (m, in N)", kPositive);
  v.field("max_height_m", max_height_m, "abort above this height over the pad (m)", kPositive);
  v.field("min_height_m", min_height_m, "abort below this height, the floor (m; the pad is 0: below it, or a touchdown would leave the fence)",
          Range::below(0.0));
}

void MissionTimings::visit(ConfigVisitor& v) {
  v.field("wait_inputs_timeout_s", wait_inputs_timeout_s, "abort when the inputs have not all arrived within this (s)", kPositive);
  v.field("stream_before_switch_s", stream_before_switch_s, "setpoints streamed before the mode switch (s)", kPositive);
  v.field("command_retry_s", command_retry_s, "a command unanswered or refused is sent again after this (s)", kPositive);
  v.field("mode_switch_timeout_s", mode_switch_timeout_s, "--arm: abort when OFFBOARD is not confirmed within this (s)", kPositive);
  v.field("arm_timeout_s", arm_timeout_s, "--arm: abort when arming is not confirmed within this (s)", kPositive);
  v.field("wait_pilot_timeout_s", wait_pilot_timeout_s, "without --arm: abort when not armed in OFFBOARD within this (s)", kPositive);
  v.field("start_tolerance_m", start_tolerance_m, "the start is reached within this distance (m)", kPositive);
  v.field("start_speed_mps", start_speed_mps, "... at a relative speed below this (m/s)", kPositive);
  v.field("start_settle_s", start_settle_s, "... held this long (s)", kNonNegative);
  v.field("start_timeout_s", start_timeout_s, "abort when the start is not reached within this after the transfer (s)", kPositive);
  v.field("transfer_speed_mps", transfer_speed_mps, "going to start: a straight line from where the vehicle engaged, at this speed (m/s)", kPositive);
  v.field("landing_speed_mps", landing_speed_mps, "after a reference that does not land: straight to the pad at this speed (m/s)", kPositive);
  v.field("landing_timeout_margin_s", landing_timeout_margin_s, "abort without touchdown by the descent's time plus this (s)", kPositive);
  v.field("touchdown_height_m", touchdown_height_m, "touchdown: the relative height at most this (m)", kPositive);
  v.field("min_thrust_hold_s", min_thrust_hold_s, "minimum thrust held after touchdown, before disarming or ending (s)", kNonNegative);
  v.field("disarm_timeout_s", disarm_timeout_s, "--arm: fail when disarming is not confirmed within this (s)", kPositive);
  v.field("abort_linger_s", abort_linger_s, "after an abort, heartbeat and logging go on this long before exit 1 (s)", kNonNegative);
}

void DivergenceRule::visit(ConfigVisitor& v) {
  v.field("max_resets", max_resets, "abort at this many estimator resets for divergence or a non-finite state", Range::atLeast(1));
  v.field("max_fallback_steps", max_fallback_steps, "abort after this many consecutive steps whose solve fell back", Range::atLeast(1));
  v.field("max_x0_from_measurement_m", max_x0_from_measurement_m,
          "abort when the MPC's x0 is this far from the newest measured position (m)", kPositive);
}

void RuntimeConfig::visit(ConfigVisitor& v) {
  v.section("systems", systems, "MAVLink system ids");
  v.field("control_period_s", control_period_s, "the control period on the monotonic clock (s)", Range::closed(0.001, 0.1));
  v.field("heartbeat_period_s", heartbeat_period_s, "coni's HEARTBEAT period (s)", Range::openLow(0.0, 2.0));
  v.field("command_delay_s", command_delay_s, "the mean delay from the step to its rates applying (s): the estimator's forward delay", Range::closed(0.0, 0.2));
  v.field("imu_filter_window", imu_filter_window, "samples in the target IMU's moving average (the estimator-off path)", Range::closed(1, 1000));
  v.section("stale", stale, "when an input is stale (abort)");
  v.section("geofence", geofence, "the relative position's fence (abort)");
  v.section("mission", mission, "the mission's timings and tolerances");
  v.section("divergence", divergence, "when the estimator diverged (abort)");
  v.section("timesync", timesync, "TIMESYNC with the autopilot");
  v.section("arrival_clock", arrival_clock, "the offset of the target's and the localisation's stamps from arrival times");
  v.field("realtime", realtime, "try SCHED_FIFO and mlockall (reported, never fatal)");
  v.field("realtime_priority", realtime_priority, "the SCHED_FIFO priority", Range::closed(1, 99));
}
}  // namespace coni::runtime
