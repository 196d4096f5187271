// coni onboard: the runtime that flies a real PX4 quadrotor over MAVLink (docs/onboard-runtime.md).
// The CLI parses, loads, installs the signal handler and reports; the loop is coni::runtime's.
#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "coni/common/config_json.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/common/reference.hpp"
#include "coni/link/url.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/px4/modes.hpp"
#include "coni/runtime/runtime.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/run_report.hpp"
#include "commands.hpp"
#include "flight_inputs.hpp"

namespace coni::cli {
namespace {

// SIGINT / SIGTERM: counted, nothing else (the loop reads the count at each deadline).
std::atomic<int> g_stop_signals{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void onStopSignal(int) { g_stop_signals.fetch_add(1, std::memory_order_relaxed); }

void installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a wait is interrupted and the loop sees the flag
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// The --set keys under "runtime.", the prefix removed; the rest stays.
std::vector<ConfigOverride> takeRuntimeOverrides(std::vector<ConfigOverride>& overrides) {
  std::vector<ConfigOverride> runtime, rest;
  for (ConfigOverride& o : overrides) {
    if (o.path.rfind("runtime.", 0) == 0) {
      if (o.origin.empty()) o.origin = o.path;
      o.path.erase(0, std::string("runtime.").size());
      runtime.push_back(std::move(o));
    } else {
      rest.push_back(std::move(o));
    }
  }
  overrides = std::move(rest);
  return runtime;
}

std::string statusText(const mavlink::Statustext& text) {
  std::size_t n = 0;
  while (n < text.text.size() && text.text[n] != '\0') ++n;
  std::string s(text.text.data(), n);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';  // a line of ours stays one line
  return s;
}

const char* commandName(std::uint16_t command, float param1) {
  if (command == px4::kCommandDoSetMode) return "set-mode-offboard";
  if (command == px4::kCommandComponentArmDisarm) return param1 > 0.5f ? "arm" : "disarm";
  return "command";
}

void writeDistribution(JsonWriter& json, std::string_view key, const runtime::Distribution& d) {
  json.beginObject(key).value("count", d.count).value("median", d.median).value("p99", d.p99).value("max", d.max).endObject();
}

struct Inputs {
  std::string scheme, reference_path;
  Eigen::Vector3d point_N_m = Eigen::Vector3d::Zero();
  std::vector<std::string> links;
  std::string vehicle, controller_preset;
  bool arm = false;
  double duration_s = 0.0;
  bool duration_given = false;
  bool reference_lands = false;
};

void writeInputs(JsonWriter& json, const Inputs& inputs, const runtime::RuntimeSetup& setup) {
  json.beginObject("inputs");
  json.value("scheme", inputs.scheme);
  if (inputs.reference_path.empty()) json.null("reference");
  else json.value("reference", inputs.reference_path);
  if (inputs.scheme == "fixed-point") {
    json.beginArray("point_N_m");
    for (int i = 0; i < 3; ++i) json.value("", inputs.point_N_m(i));
    json.endArray();
  } else {
    json.null("point_N_m");
  }
  json.beginArray("links");
  for (const std::string& link : inputs.links) json.value("", link);
  json.endArray();
  json.value("vehicle", inputs.vehicle);
  json.value("hover_throttle", setup.vehicle.hover_throttle);
  json.value("controller_preset", inputs.controller_preset);
  json.value("arm", inputs.arm);
  json.value("duration_s", inputs.duration_s);
  json.value("reference_lands", inputs.reference_lands);
  writeConfigJson(json, "runtime", setup.config);
  writeConfigJson(json, "controller", setup.controller);
  sim::writeControllerModelJson(json, setup.controller, setup.vehicle);  // the MPC's bounds, as coni fly names them
  json.endObject();
}

std::string resultJson(const Inputs& inputs, const runtime::RuntimeSetup& setup, const runtime::RuntimeResult& r) {
  JsonWriter json;
  json.beginObject();
  writeInputs(json, inputs, setup);
  // outcome and touchdown in coni fly's shape and names (sim/src/run_report.cpp), so that one
  // reader serves simulated and real flights; the fields only one of them has are its own.
  const bool completed = r.phase == runtime::Phase::kDone;
  json.beginObject("outcome").value("status", completed ? "completed" : "aborted").value("succeeded", completed);
  json.value("time_s", r.duration_s);
  if (r.reason == runtime::AbortReason::kNone) json.null("abort_reason");
  else json.value("abort_reason", runtime::abortReasonName(r.reason));
  json.endObject();
  json.value("exit_code", r.exit_code);
  json.value("duration_s", r.duration_s);
  json.beginArray("transitions");
  for (const runtime::Transition& t : r.transitions) {
    json.beginObject().value("t_s", t.t_s).value("from", runtime::phaseName(t.from)).value("to", runtime::phaseName(t.to));
    if (t.reason == runtime::AbortReason::kNone) json.null("reason");
    else json.value("reason", runtime::abortReasonName(t.reason));
    json.endObject();
  }
  json.endArray();
  json.beginArray("statustexts");
  for (const runtime::ReceivedText& t : r.statustexts) {
    mavlink::Statustext text;
    std::copy(t.text.begin(), t.text.begin() + text.text.size(), text.text.begin());
    json.beginObject().value("t_s", t.t_s).value("system", static_cast<int>(t.system_id)).value("severity", static_cast<int>(t.severity));
    json.value("text", statusText(text)).endObject();
  }
  json.endArray();
  if (r.tracking_start_s < 0.0) json.null("tracking_start_s");
  else json.value("tracking_start_s", r.tracking_start_s);
  if (inputs.reference_lands || r.touchdown.reached) {
    json.beginObject("touchdown").value("reached", r.touchdown.reached);
    if (r.touchdown.reached) {
      json.value("on_pad", r.touchdown.on_pad).value("time_s", r.touchdown.t_s);
      json.value("position_error_m", r.touchdown.horizontal_m).value("relative_speed_mps", r.touchdown.speed_mps);
      json.value("height_m", r.touchdown.height_m);
    } else {
      json.null("on_pad").null("time_s").null("position_error_m").null("relative_speed_mps").null("height_m");
    }
    json.endObject();
  } else {
    json.null("touchdown");  // a flight that does not land
  }
  // Frames by message and sender system.
  json.beginObject("frames");
  for (std::size_t m = 0; m < runtime::kMessageKinds; ++m) {
    bool any = false;
    for (std::uint64_t n : r.counts.frames[m]) any = any || n > 0;
    if (!any) continue;
    json.beginObject(runtime::kCountedMessages[m].name);
    for (int system = 0; system < 256; ++system)
      if (const std::uint64_t n = r.counts.frames[m][static_cast<std::size_t>(system)]) json.value(std::to_string(system), n);
    json.endObject();
  }
  json.endObject();
  json.beginObject("refused");
  for (int i = 0; i < static_cast<int>(runtime::Refusal::kCount); ++i)
    json.value(runtime::refusalName(static_cast<runtime::Refusal>(i)), r.counts.refused[static_cast<std::size_t>(i)]);
  json.endObject();
  json.beginObject("accepted")
      .value("relative_states", r.counts.relative_states)
      .value("target_imu_samples", r.counts.target_imu_samples)
      .value("autopilot_heartbeats", r.counts.heartbeats)
      .value("autopilot_imu", r.counts.autopilot_imu)
      .value("autopilot_attitude", r.counts.autopilot_attitude)
      .value("ignored", r.counts.ignored)
      .endObject();
  json.beginArray("links");
  for (const runtime::LinkReport& link : r.links) {
    const mavlink::ParserStats& p = link.parser;
    json.beginObject().value("url", link.url);
    json.value("bytes_in", link.counters.bytes_in).value("bytes_out", link.counters.bytes_out);
    json.value("send_failures", link.counters.send_failures).value("sends_without_peer", link.counters.sends_without_peer);
    json.beginObject("parser").value("bytes", p.bytes).value("frames", p.frames).value("garbage_bytes", p.garbage_bytes);
    json.value("bad_checksum", p.bad_checksum).value("unknown_message_id", p.unknown_message_id).value("bad_length", p.bad_length);
    json.value("unsupported_incompat_flags", p.unsupported_incompat_flags).value("mavlink1_frames", p.mavlink1_frames);
    json.value("other_frames", p.other_frames).value("other_bytes", p.other_bytes);
    json.value("sequence_gaps", p.sequence_gaps).value("sequence_missed", p.sequence_missed).endObject();
    json.endObject();
  }
  json.endArray();
  json.beginObject("clocks");
  json.beginObject("autopilot_timesync").value("converged", r.timesync_converged).value("offset_s", r.timesync_offset_s);
  json.value("rtt_s", r.timesync_rtt_s).value("requests_sent", r.timesync.requests_sent).value("replies_used", r.timesync.replies_used);
  json.value("requests_answered", r.timesync.requests_answered).value("resets", r.timesync.resets).endObject();
  json.beginObject("relative_state").value("offset_s", r.relative_offset_s).value("resets", r.relative_clock_resets).endObject();
  json.beginObject("target_imu").value("offset_s", r.imu_offset_s).value("resets", r.imu_clock_resets).endObject();
  json.endObject();
  json.value("steps", r.steps).value("overruns", r.overruns).value("setpoints_sent", r.setpoints_sent);
  json.value("heartbeats_sent", r.heartbeats_sent).value("commands_sent", r.commands_sent);
  json.value("statustexts_sent", r.statustexts_sent).value("send_failures", r.send_failures);
  writeDistribution(json, "latency_us", r.latency_us);
  writeDistribution(json, "cpu_per_period_us", r.cpu_us);
  writeDistribution(json, "step_time_us", r.step_us);
  json.value("records_dropped", r.records_dropped);
  json.value("tracking_steps", r.tracking_steps);
  if (r.tracking_steps == 0) {
    json.null("mean_error_m").null("max_error_m");
  } else {
    json.value("mean_error_m", r.mean_error_m).value("max_error_m", r.max_error_m);
  }
  json.beginObject("realtime").value("scheduling", r.realtime_scheduling).value("scheduling_note", r.realtime_scheduling_note);
  json.value("memory_locked", r.memory_locked).value("memory_lock_note", r.memory_lock_note).endObject();
  json.endObject();
  return json.text();
}

}  // namespace

int onboardCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni onboard (--ref REF.csv | --point X,Y,Z) --link URL [--link URL ...] [--vehicle V.yaml] [--controller NAME] [--arm] [--duration S] [-o LOG.csv] [--json]",
                      "Flies CoNi-MPC on a companion computer: the relative state (ODOMETRY, system 3) and the\n"
                      "target's IMU (HIGHRES_IMU, system 2) in, SET_ATTITUDE_TARGET to PX4 (system 1) out at 100 Hz.\n"
                      "Waits for inputs, streams, (with --arm: switches to OFFBOARD and arms), goes to the\n"
                      "reference's start, tracks, lands. Exit 0 completed, 1 aborted, 2 bad input.");
  std::optional<std::string> ref, point, vehicle, runtime_config, log_path;
  std::vector<std::string> links, set;
  std::optional<double> duration_s;
  bool arm = false, json = false, force = false;
  command.option("--ref", ref, "REF.csv", "fly a reference file (the fixed-plan scheme)");
  command.option("--point", point, "X,Y,Z", "hold a point of N (the fixed-point scheme), level, yaw 0, then land")
      ->check(CLI::Validator([](std::string& text) { return parsePointOption("point", text), std::string(); }, ""));
  command.option("--link", links, "URL", "a MAVLink link: udpin://IP:PORT, udpout://IP:PORT or serial://DEVICE:BAUD");
  command.option("--vehicle", vehicle, "V.yaml", "the vehicle flown (a shipped name or a file; default paper): its hover throttle scales the thrust");
  command.flag("--arm", arm, "switch to OFFBOARD, arm and disarm (each COMMAND_ACK checked); without it coni waits for a pilot");
  command.option("--duration", duration_s, "S", "tracking's length (default: 20 s for a point; the reference plus 5 s, or 3 laps)")
      ->check(inRange(0.0, 3600.0, "s"));
  command.option("--runtime-config", runtime_config, "RUNTIME.yaml", "the runtime config (system ids, thresholds, timings; docs/onboard-runtime.md)");
  command.option("--set", set, "KEY=VALUE", "override a config key: runtime.KEY for the runtime, controller.KEY for the controller");
  command.option("-o", log_path, "LOG.csv", "write the flight log (no truth columns)");
  command.flag("--json", json, "print one JSON object at the end instead of a line per transition");
  command.flag("--force", force, "fly a reference that fails coni check against the controller's limits on this vehicle");
  ControllerOptions controller;
  controller.declare(command);
  if (!command.parse(argv, out)) return 0;
  if (ref.has_value() == point.has_value()) throw InputError("give exactly one of --ref REF.csv and --point X,Y,Z");
  if (links.empty()) throw InputError("give at least one --link URL (udpin://IP:PORT, udpout://IP:PORT, serial://DEVICE:BAUD)");
  if (log_path) requireOutputPath(*log_path);

  runtime::RuntimeSetup setup;
  Inputs inputs;
  for (const std::string& text : links) {
    setup.links.push_back(link::parseLinkUrl(text));
    inputs.links.push_back(text);
  }
  std::vector<ConfigOverride> overrides = setOverrides(set);
  const std::vector<ConfigOverride> controller_overrides = takeControllerOverrides(overrides);
  const std::vector<ConfigOverride> runtime_overrides = takeRuntimeOverrides(overrides);
  if (!overrides.empty())
    throw InputError("--set " + overrides.front().path + ": coni onboard takes runtime.KEY and controller.KEY keys only");
  loadConfig(runtime_config.value_or(""), runtime_overrides, setup.config);
  setup.controller = loadControllerConfig(controller, controller_overrides);
  inputs.controller_preset = controller.preset.value_or(onboard::kDefaultControllerPreset);
  inputs.vehicle = vehicle.value_or(vehicles::kDefaultVehicle);
  setup.vehicle = vehicles::loadVehicle(inputs.vehicle);

  std::unique_ptr<mpc::ReferenceWindow> window;
  sim::FlightRules rules;
  if (point) {
    inputs.scheme = "fixed-point";
    inputs.point_N_m = parsePointOption("point", *point);
    window = std::make_unique<mpc::FixedPointWindow>(inputs.point_N_m);
    rules = sim::fixedPointRules();
  } else {
    inputs.scheme = "fixed-plan";
    inputs.reference_path = *ref;
    Reference reference = parseReference(readInputFile(inputs.reference_path, kMaxCsvBytes), inputs.reference_path);
    if (!force)
      requireReferenceWithinLimits(reference, inputs.reference_path,
                                   onboard::mpcOnVehicle(setup.controller, onboard::modelledVehicle(setup.controller, setup.vehicle)));
    rules = sim::fixedPlanRules(reference);
    setup.reference_end_s = reference.samples.back().t_s;
    window = std::make_unique<mpc::FixedPlanWindow>(std::move(reference));
  }
  inputs.duration_s = duration_s.value_or(rules.duration_s);
  inputs.arm = arm;
  inputs.reference_lands = rules.stop_at_touchdown;
  setup.reference = window.get();
  setup.arm = inputs.arm;
  setup.track_duration_s = inputs.duration_s;
  setup.reference_lands = rules.stop_at_touchdown;
  const sim::FlightOptions flight_rules;  // the simulator's pad and touchdown rules
  setup.pad_radius_m = flight_rules.pad_radius_m;
  setup.touchdown_max_speed_mps = flight_rules.touchdown_max_speed_mps;
  setup.keep_log = log_path.has_value();

  installStopHandlers();
  const auto on_event = [&](const runtime::RuntimeEvent& e) {
    if (json) return;
    char line[200];
    switch (e.kind) {
      case runtime::RuntimeEventKind::kTransition:
        if (e.transition.to == runtime::Phase::kAborted)
          std::snprintf(line, sizeof line, "%9.3f s  abort: %s", e.t_s, runtime::abortReasonName(e.transition.reason));
        else
          std::snprintf(line, sizeof line, "%9.3f s  %s -> %s", e.t_s, runtime::phaseName(e.transition.from), runtime::phaseName(e.transition.to));
        break;
      case runtime::RuntimeEventKind::kCommandSent:
        std::snprintf(line, sizeof line, "%9.3f s  sent %s (MAV_CMD %u)", e.t_s, commandName(e.command.command, e.command.param1),
                      static_cast<unsigned>(e.command.command));
        break;
      case runtime::RuntimeEventKind::kCommandAck:
        std::snprintf(line, sizeof line, "%9.3f s  ack MAV_CMD %u: %s", e.t_s, static_cast<unsigned>(e.ack.command),
                      px4::commandResultName(e.ack.result));
        break;
      case runtime::RuntimeEventKind::kStatustext:
        std::snprintf(line, sizeof line, "%9.3f s  statustext from system %u (severity %u): %s", e.t_s, static_cast<unsigned>(e.system_id),
                      static_cast<unsigned>(e.text.severity), statusText(e.text).c_str());
        break;
      case runtime::RuntimeEventKind::kAutopilotState:
        std::snprintf(line, sizeof line, "%9.3f s  autopilot: %s, %s", e.t_s, e.armed ? "armed" : "disarmed", px4::modeName(e.custom_mode).c_str());
        break;
      default:
        return;
    }
    out << line << '\n' << std::flush;
  };
  const runtime::RuntimeResult result = runtime::runOnboard(setup, g_stop_signals, on_event);
  const std::string report = resultJson(inputs, setup, result);
  if (log_path) {
    // What the onboard computer knows: the truth group left out (docs/flight-log.md).
    sim::writeFlightLog(*log_path, result.log, report, sim::FlightLogContent::kOnboard);
  }
  if (json) {
    out << report << '\n';
  } else {
    char line[240];
    std::snprintf(line, sizeof line, "%s%s%s: %llu steps, %llu overruns, latency median %.0f us p99 %.0f us, mean e %.3f m over %llu tracking steps",
                  result.phase == runtime::Phase::kDone ? "completed" : "aborted",
                  result.reason == runtime::AbortReason::kNone ? "" : ": ",
                  result.reason == runtime::AbortReason::kNone ? "" : runtime::abortReasonName(result.reason),
                  static_cast<unsigned long long>(result.steps), static_cast<unsigned long long>(result.overruns), result.latency_us.median,
                  result.latency_us.p99, result.mean_error_m, static_cast<unsigned long long>(result.tracking_steps));
    out << line << '\n';
    if (!result.realtime_scheduling) out << "real-time scheduling not granted: " << result.realtime_scheduling_note << '\n';
    if (!result.memory_locked) out << "memory not locked: " << result.memory_lock_note << '\n';
  }
  return result.exit_code;
}

}  // namespace coni::cli
