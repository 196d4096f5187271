#pragma once
// What `coni onboard` is told beyond the controller (docs/onboard-runtime.md): who is who on
// the link, the control period, when an input is stale, the geofence, the mission's timings and
// the rule that says the estimator diverged. Drake style: defaults in class, visit() names every
// field with its range (validateConfig checks them); a validate() holds the rules between fields.
#include "coni/common/config.hpp"
#include "coni/link/clock.hpp"

namespace coni::runtime {

struct SystemIds {
  int autopilot = 1;     // PX4 (component 1); coni sends as this system too, component 191
  int target = 2;        // the target vehicle: its HIGHRES_IMU
  int localisation = 3;  // the relative localisation: its body-FRD ODOMETRY
  void visit(ConfigVisitor& v);
  void validate() const;  // the three ids differ
};

// Inputs older than these (on the monotonic clock, from the stamp the input describes) abort.
// The localisation's nominal rate is 30-100 Hz and the target IMU's 100-400 Hz: 0.25 s is 7 to
// 25 lost measurements, 0.1 s 10 to 40 lost IMU samples, beyond any normal jitter and well
// inside PX4's own 1 s offboard-loss timeout.
struct StaleLimits {
  double relative_state_s = 0.25;
  double target_imu_s = 0.1;
  double autopilot_heartbeat_s = 3.0;  // PX4 sends 1 Hz: three missed
  void visit(ConfigVisitor& v);
};

// On the newest relative position (N): a cylinder about the pad's vertical axis.
struct Geofence {
  double radius_m = 6.0;       // horizontal distance from N's z axis
  double max_height_m = 4.0;   // above the pad
  double min_height_m = -0.5;  // the floor: below the deck (the pad is 0)
  void visit(ConfigVisitor& v);
};

struct MissionTimings {
  double wait_inputs_timeout_s = 10.0;    // relative state, target IMU and the autopilot's heartbeat all arriving
  double stream_before_switch_s = 1.5;    // setpoints streamed before the mode switch (PX4 wants them first)
  double command_retry_s = 1.0;           // a command unanswered or refused this long is sent again
  double mode_switch_timeout_s = 5.0;     // --arm: OFFBOARD confirmed by ACK and HEARTBEAT within this
  double arm_timeout_s = 10.0;            // --arm: arming retried within this (PX4 refuses for seconds after boot)
  double wait_pilot_timeout_s = 120.0;    // without --arm: a pilot's switch to OFFBOARD, armed, within this
  double start_tolerance_m = 0.15;        // go to start: within this of the reference's start
  double start_speed_mps = 0.25;          // ... and slower than this
  double start_settle_s = 1.0;            // ... for this long
  double start_timeout_s = 30.0;          // else abort, counted from the transfer's end
  double transfer_speed_mps = 0.5;        // going to start: a straight line from where it engaged, at this speed
  double landing_speed_mps = 0.3;         // a reference that does not land: straight to the pad at this speed
  double landing_timeout_margin_s = 10.0; // touchdown within the descent's time plus this
  double touchdown_height_m = 0.06;       // touchdown: relative height at most this (paper skids 0.02 m below the centre, noise 0.025 m)
  double min_thrust_hold_s = 4.0;         // minimum thrust after touchdown before disarming (PX4's land detector needs about 3 s)
  double disarm_timeout_s = 10.0;         // --arm: disarming retried within this
  double abort_linger_s = 2.0;            // after an abort: heartbeat and logging go on this long, then exit 1
  void visit(ConfigVisitor& v);
};

// The estimator diverged (abort) when any holds.
struct DivergenceRule {
  int max_resets = 3;                   // estimator resets for divergence or a non-finite state
  int max_fallback_steps = 25;          // consecutive steps whose solve fell back (0.25 s at 100 Hz)
  double max_x0_from_measurement_m = 1.0;  // |x0 - newest measurement| in position (x0 is predicted ahead by the delay)
  void visit(ConfigVisitor& v);
};

struct RuntimeConfig {
  SystemIds systems;
  double control_period_s = 0.01;
  double heartbeat_period_s = 1.0;
  double command_delay_s = 0.01;  // the known mean delay from the step to the rates applying (link, PX4's rate loop): measure it
  int imu_filter_window = 10;  // the paper's moving average of the target IMU (the estimator-off path)
  StaleLimits stale;
  Geofence geofence;
  MissionTimings mission;
  DivergenceRule divergence;
  link::TimesyncConfig timesync;
  link::ArrivalClockConfig arrival_clock;
  bool realtime = true;  // try SCHED_FIFO and mlockall (reported, never fatal)
  int realtime_priority = 50;
  void visit(ConfigVisitor& v);
};

}  // namespace coni::runtime
