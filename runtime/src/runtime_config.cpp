#include "coni/runtime/runtime_config.hpp"

#include <cmath>
#include <string>

#include "coni/common/error.hpp"

namespace coni::runtime {
namespace {

void require(bool ok, const std::string& field, double value, const char* what) {
  if (!ok) throw InputError(field + ": " + what + ", got " + formatNumber(value));
}
void positive(const std::string& field, double value) { require(std::isfinite(value) && value > 0.0, field, value, "must be > 0"); }
void systemId(const std::string& field, int value) { require(value >= 1 && value <= 255, field, value, "must be a system id in [1, 255]"); }

}  // namespace

void SystemIds::visit(ConfigVisitor& v) {
  v.field("autopilot", autopilot, "the autopilot's system id (PX4, component 1); coni sends as it, component 191");
  v.field("target", target, "the target vehicle's system id: its HIGHRES_IMU");
  v.field("localisation", localisation, "the relative localisation's system id: its body-FRD ODOMETRY");
}
void SystemIds::validate() const {
  systemId("autopilot", autopilot);
  systemId("target", target);
  systemId("localisation", localisation);
  if (target == autopilot || localisation == autopilot || target == localisation)
    throw InputError("systems: the autopilot, target and localisation ids must differ, got " + std::to_string(autopilot) + ", " +
                     std::to_string(target) + ", " + std::to_string(localisation));
}

void StaleLimits::visit(ConfigVisitor& v) {
  v.field("relative_state_s", relative_state_s, "abort when the newest relative state describes a time older than this (s)");
  v.field("target_imu_s", target_imu_s, "abort when the newest target IMU sample is older than this (s)");
  v.field("autopilot_heartbeat_s", autopilot_heartbeat_s, "abort when no autopilot HEARTBEAT arrived for this long (s)");
}
void StaleLimits::validate() const {
  positive("relative_state_s", relative_state_s);
  positive("target_imu_s", target_imu_s);
  positive("autopilot_heartbeat_s", autopilot_heartbeat_s);
}

void Geofence::visit(ConfigVisitor& v) {
  v.field("radius_m", radius_m, "abort beyond this horizontal distance from the pad's vertical axis (m, in N)");
  v.field("max_height_m", max_height_m, "abort above this height over the pad (m)");
  v.field("min_height_m", min_height_m, "abort below this height, the floor (m; the pad is 0)");
}
void Geofence::validate() const {
  positive("radius_m", radius_m);
  positive("max_height_m", max_height_m);
  require(std::isfinite(min_height_m) && min_height_m < 0.0, "min_height_m", min_height_m,
          "must be below the pad (< 0), or a touchdown would leave the fence");
}

void MissionTimings::visit(ConfigVisitor& v) {
  v.field("wait_inputs_timeout_s", wait_inputs_timeout_s, "abort when the inputs have not all arrived within this (s)");
  v.field("stream_before_switch_s", stream_before_switch_s, "setpoints streamed before the mode switch (s)");
  v.field("command_retry_s", command_retry_s, "a command unanswered or refused is sent again after this (s)");
  v.field("mode_switch_timeout_s", mode_switch_timeout_s, "--arm: abort when OFFBOARD is not confirmed within this (s)");
  v.field("arm_timeout_s", arm_timeout_s, "--arm: abort when arming is not confirmed within this (s)");
  v.field("wait_pilot_timeout_s", wait_pilot_timeout_s, "without --arm: abort when not armed in OFFBOARD within this (s)");
  v.field("start_tolerance_m", start_tolerance_m, "the start is reached within this distance (m)");
  v.field("start_speed_mps", start_speed_mps, "... at a relative speed below this (m/s)");
  v.field("start_settle_s", start_settle_s, "... held this long (s)");
  v.field("start_timeout_s", start_timeout_s, "abort when the start is not reached within this after the transfer (s)");
  v.field("transfer_speed_mps", transfer_speed_mps, "going to start: a straight line from where the vehicle engaged, at this speed (m/s)");
  v.field("landing_speed_mps", landing_speed_mps, "after a reference that does not land: straight to the pad at this speed (m/s)");
  v.field("landing_timeout_margin_s", landing_timeout_margin_s, "abort without touchdown by the descent's time plus this (s)");
  v.field("touchdown_height_m", touchdown_height_m, "touchdown: the relative height at most this (m)");
  v.field("min_thrust_hold_s", min_thrust_hold_s, "minimum thrust held after touchdown, before disarming or ending (s)");
  v.field("disarm_timeout_s", disarm_timeout_s, "--arm: fail when disarming is not confirmed within this (s)");
  v.field("abort_linger_s", abort_linger_s, "after an abort, heartbeat and logging go on this long before exit 1 (s)");
}
void MissionTimings::validate() const {
  positive("wait_inputs_timeout_s", wait_inputs_timeout_s);
  positive("stream_before_switch_s", stream_before_switch_s);
  positive("command_retry_s", command_retry_s);
  positive("mode_switch_timeout_s", mode_switch_timeout_s);
  positive("arm_timeout_s", arm_timeout_s);
  positive("wait_pilot_timeout_s", wait_pilot_timeout_s);
  positive("start_tolerance_m", start_tolerance_m);
  positive("start_speed_mps", start_speed_mps);
  require(std::isfinite(start_settle_s) && start_settle_s >= 0.0, "start_settle_s", start_settle_s, "must be >= 0");
  positive("start_timeout_s", start_timeout_s);
  positive("transfer_speed_mps", transfer_speed_mps);
  positive("landing_speed_mps", landing_speed_mps);
  positive("landing_timeout_margin_s", landing_timeout_margin_s);
  positive("touchdown_height_m", touchdown_height_m);
  require(std::isfinite(min_thrust_hold_s) && min_thrust_hold_s >= 0.0, "min_thrust_hold_s", min_thrust_hold_s, "must be >= 0");
  positive("disarm_timeout_s", disarm_timeout_s);
  require(std::isfinite(abort_linger_s) && abort_linger_s >= 0.0, "abort_linger_s", abort_linger_s, "must be >= 0");
}

void DivergenceRule::visit(ConfigVisitor& v) {
  v.field("max_resets", max_resets, "abort at this many estimator resets for divergence or a non-finite state");
  v.field("max_fallback_steps", max_fallback_steps, "abort after this many consecutive steps whose solve fell back");
  v.field("max_x0_from_measurement_m", max_x0_from_measurement_m,
          "abort when the MPC's x0 is this far from the newest measured position (m)");
}
void DivergenceRule::validate() const {
  require(max_resets >= 1, "max_resets", max_resets, "must be >= 1");
  require(max_fallback_steps >= 1, "max_fallback_steps", max_fallback_steps, "must be >= 1");
  positive("max_x0_from_measurement_m", max_x0_from_measurement_m);
}

void RuntimeConfig::visit(ConfigVisitor& v) {
  v.section("systems", systems, "MAVLink system ids");
  v.field("control_period_s", control_period_s, "the control period on the monotonic clock (s)");
  v.field("heartbeat_period_s", heartbeat_period_s, "coni's HEARTBEAT period (s)");
  v.field("command_delay_s", command_delay_s, "the mean delay from the step to its rates applying (s): the estimator's forward delay");
  v.field("imu_filter_window", imu_filter_window, "samples in the target IMU's moving average (the estimator-off path)");
  v.section("stale", stale, "when an input is stale (abort)");
  v.section("geofence", geofence, "the relative position's fence (abort)");
  v.section("mission", mission, "the mission's timings and tolerances");
  v.section("divergence", divergence, "when the estimator diverged (abort)");
  v.section("timesync", timesync, "TIMESYNC with the autopilot");
  v.section("arrival_clock", arrival_clock, "the offset of the target's and the localisation's stamps from arrival times");
  v.field("realtime", realtime, "try SCHED_FIFO and mlockall (reported, never fatal)");
  v.field("realtime_priority", realtime_priority, "the SCHED_FIFO priority");
}
// The sections' own rules run in validateConfig, each under its section's path.
void RuntimeConfig::validate() const {
  require(std::isfinite(control_period_s) && control_period_s >= 0.001 && control_period_s <= 0.1, "control_period_s",
          control_period_s, "must be in [0.001, 0.1] s");
  require(std::isfinite(heartbeat_period_s) && heartbeat_period_s > 0.0 && heartbeat_period_s <= 2.0, "heartbeat_period_s",
          heartbeat_period_s, "must be in (0, 2] s (PX4 reports the onboard computer lost after 5 s)");
  require(std::isfinite(command_delay_s) && command_delay_s >= 0.0 && command_delay_s <= 0.2, "command_delay_s", command_delay_s,
          "must be in [0, 0.2] s");
  require(imu_filter_window >= 1 && imu_filter_window <= 1000, "imu_filter_window", imu_filter_window, "must be in [1, 1000]");
  require(realtime_priority >= 1 && realtime_priority <= 99, "realtime_priority", realtime_priority, "must be in [1, 99]");
}

}  // namespace coni::runtime
