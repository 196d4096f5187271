#pragma once
// The real-time loop of `coni onboard` (docs/onboard-runtime.md): at absolute deadlines on
// CLOCK_MONOTONIC, the mission's tick, the controller's step on the active window and the
// setpoint sent; between deadlines the links are read as frames arrive (ppoll until the
// deadline) and every accepted input goes to the controller at once. Nothing in the loop
// allocates (the buffers are sized before it starts) or throws; overruns, the input-to-setpoint
// latency and the CPU time of each period are counted. SCHED_FIFO and mlockall are tried and
// their outcome reported, never fatal. A library never prints: what happens goes to on_event.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "coni/link/link.hpp"
#include "coni/link/url.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/runtime/input_mapping.hpp"
#include "coni/runtime/mission.hpp"
#include "coni/runtime/runtime_config.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace coni::runtime {

struct RuntimeSetup {
  std::vector<link::LinkUrl> links;
  RuntimeConfig config;
  onboard::OnboardConfig controller;
  vehicles::VehicleDescription vehicle;        // the one flown: its hover throttle scales the thrust
  const mpc::ReferenceWindow* reference = nullptr;  // in its own time (0 = tracking's start)
  bool arm = false;
  double track_duration_s = 20.0;
  bool reference_lands = false;
  double reference_end_s = 0.0;  // a landing reference's last sample (touchdown is taken from then on)
  double pad_radius_m = 0.25;            // sim::FlightOptions' flight rules
  double touchdown_max_speed_mps = 1.0;
  bool keep_log = false;                 // the flight-log rows (-o)
};

enum class RuntimeEventKind {
  kLoopStarted,     // right before the first deadline
  kTransition,      // the mission's (its STATUSTEXT sent)
  kCommandSent,     // a COMMAND_LONG (only with --arm)
  kCommandAck,      // from the autopilot
  kStatustext,      // received (from the autopilot or anyone else)
  kAutopilotState,  // the autopilot's HEARTBEAT changed its armed flag or custom mode
  kLoopEnded,       // right after the last period
};

struct RuntimeEvent {
  RuntimeEventKind kind = RuntimeEventKind::kLoopStarted;
  double t_s = 0.0;  // since the loop started
  Transition transition;               // kTransition (its t_s since the loop started)
  mavlink::CommandLong command;        // kCommandSent
  mavlink::CommandAck ack;             // kCommandAck
  mavlink::Statustext text;            // kStatustext
  std::uint8_t system_id = 0;          // kStatustext's sender
  bool armed = false;                  // kAutopilotState
  std::uint32_t custom_mode = 0;       // kAutopilotState: PX4's (px4::modeName)
};

// A STATUSTEXT received, as the report keeps it.
struct ReceivedText {
  double t_s = 0.0;  // since the loop started
  std::uint8_t system_id = 0, severity = 0;
  std::array<char, 51> text{};  // NUL-terminated
};

// Median, p99 and max of what each period recorded.
struct Distribution {
  std::uint64_t count = 0;
  double median = 0.0, p99 = 0.0, max = 0.0;
};

struct LinkReport {
  std::string url;
  mavlink::ParserStats parser;
  link::LinkCounters counters;
};

struct RuntimeResult {
  Phase phase = Phase::kWaitingForInputs;  // the last: done or aborted
  AbortReason reason = AbortReason::kNone;
  int exit_code = 1;
  std::vector<Transition> transitions;     // t_s since the loop started
  static constexpr std::size_t kMaxTexts = 256;
  std::vector<ReceivedText> statustexts;   // the first kMaxTexts received
  Touchdown touchdown;                     // t_s since the loop started
  double tracking_start_s = -1.0;          // since the loop started; -1 when tracking never began
  double duration_s = 0.0;                 // the loop's
  InputCounts counts;
  std::vector<LinkReport> links;
  link::TimesyncStats timesync;
  bool timesync_converged = false;
  double timesync_offset_s = 0.0, timesync_rtt_s = 0.0;
  double relative_offset_s = 0.0, imu_offset_s = 0.0;
  std::uint64_t relative_clock_resets = 0, imu_clock_resets = 0;
  std::uint64_t steps = 0, overruns = 0, setpoints_sent = 0, heartbeats_sent = 0, commands_sent = 0, send_failures = 0;
  std::uint64_t statustexts_sent = 0;
  Distribution latency_us;  // from the arrival of the newest input a step used to its setpoint's send
  Distribution cpu_us;      // the loop thread's CPU time of each period
  Distribution step_us;     // the controller's step
  std::uint64_t tracking_steps = 0;  // with e
  double mean_error_m = 0.0, max_error_m = 0.0;  // e on the newest measurement against the reference, over tracking
  std::uint64_t records_dropped = 0;  // periods past the buffers' capacity (log, distributions)
  bool realtime_scheduling = false, memory_locked = false;
  std::string realtime_scheduling_note, memory_lock_note;  // why not (empty when granted, or not tried)
  std::vector<sim::FlightLogRow> log;  // with keep_log: one row per streamed period, no truth
};

// The capacity of the per-period buffers: the longest the mission can last under config at
// the given tracking length (every phase at its bound), plus a margin.
double longestRun_s(const RuntimeConfig& config, const RuntimeSetup& setup);

// Opens the links (InputError naming a URL that cannot be opened), then runs the mission until
// it finishes. `stop_signals` is what the signal handler counts: the first aborts, one more
// ends an abort's linger.
RuntimeResult runOnboard(const RuntimeSetup& setup, const std::atomic<int>& stop_signals,
                         const std::function<void(const RuntimeEvent&)>& on_event);

}  // namespace coni::runtime
