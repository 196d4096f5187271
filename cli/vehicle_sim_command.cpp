// coni vehicle-sim: the simulator as PX4, the target vehicle and the localisation towards a
// MAVLink link (docs/vehicle-sim.md). Parses, runs, reports.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>

#include "coni/common/config_json.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/common/rotation.hpp"
#include "coni/link/url.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/vehicle_sim/runner.hpp"
#include "coni/vehicle_sim/truth_log.hpp"
#include "commands.hpp"
#include "flight_inputs.hpp"

namespace coni::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void onVehicleSimStopSignal(int) { g_stop = 1; }

double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

void writeVector(JsonWriter& json, std::string_view key, const Eigen::Vector3d& v) {
  json.beginArray(key).value("", v.x()).value("", v.y()).value("", v.z()).endArray();
}

void writeReport(JsonWriter& json, const vehicle_sim::VehicleSimulation& s, const vehicle_sim::RunStats& run) {
  const double t0 = run.start_monotonic_s;
  json.beginObject("clock")
      .value("start_monotonic_s", t0)
      .value("unix_at_start_s", run.unix_at_start_s)
      .value("wall_s", run.wall_s)
      .value("simulated_s", s.time_s())
      .value("stopped_by_signal", run.stopped_by_signal)
      .value("loop_turns", run.loop_turns)
      .value("behind_turns", run.behind_turns)
      .value("max_behind_s", run.max_behind_s)
      .endObject();
  json.beginObject("link")
      .value("datagrams_sent", run.datagrams_sent)
      .value("send_failures", run.send_failures)
      .value("datagrams_received", run.datagrams_received)
      .value("frames", run.parser.frames)
      .value("garbage_bytes", run.parser.garbage_bytes)
      .value("bad_checksum", run.parser.bad_checksum)
      .value("unknown_message_id", run.parser.unknown_message_id)
      .value("sequence_gaps", run.parser.sequence_gaps)
      .endObject();
  const vehicle_sim::ReceivedCounts& r = s.received();
  json.beginObject("received")
      .value("frames", r.frames)
      .value("setpoints", r.setpoints)
      .value("setpoints_not_ours", r.setpoints_not_ours)
      .value("setpoints_non_finite", r.setpoints_non_finite)
      .value("heartbeats", r.heartbeats)
      .value("commands", r.commands)
      .value("statustexts", r.statustexts)
      .value("timesync_requests", r.timesync_requests)
      .value("timesync_replies", r.timesync_replies)
      .value("echoes", r.echoes)
      .value("other", r.other)
      .endObject();
  const vehicle_sim::StreamCounts& c = s.sent();
  json.beginObject("sent")
      .value("autopilot_heartbeat", c.autopilot_heartbeat)
      .value("autopilot_imu", c.autopilot_imu)
      .value("attitude", c.attitude)
      .value("local_odometry", c.local_odometry)
      .value("timesync_requests", c.timesync_requests)
      .value("timesync_answers", c.timesync_answers)
      .value("acks", c.acks)
      .value("statustexts", c.statustexts)
      .value("target_imu", c.target_imu)
      .value("odometry", c.odometry)
      .value("forwarded_heartbeats", c.forwarded_heartbeats)
      .value("target_imu_withheld", c.imu_samples_withheld)
      .value("odometry_withheld", c.measurements_withheld)
      .endObject();
  json.beginObject("injected");
  for (std::size_t k = 0; k < std::size(vehicle_sim::kInjectionKinds); ++k)
    json.value(vehicle_sim::injectionKindName(vehicle_sim::kInjectionKinds[k]), run.injected[k]);
  json.endObject();

  // Setpoints and their rate: over the span they streamed, and the longest silence inside it.
  const std::vector<double>& times = s.setpointTimes_s();
  json.beginObject("setpoints").value("count", static_cast<std::uint64_t>(times.size()));
  if (times.size() >= 2) {
    double max_gap = 0.0;
    for (std::size_t i = 1; i < times.size(); ++i) max_gap = std::max(max_gap, times[i] - times[i - 1]);
    json.value("first_s", times.front()).value("last_s", times.back()).value("last_monotonic_s", t0 + times.back());
    json.value("rate_hz", static_cast<double>(times.size() - 1) / (times.back() - times.front())).value("max_gap_s", max_gap);
  } else {
    json.null("first_s").null("last_s").null("last_monotonic_s").null("rate_hz").null("max_gap_s");
  }
  json.value("obeyed", s.autopilot().setpointsObeyed()).endObject();

  const vehicle_sim::Autopilot& a = s.autopilot();
  json.beginArray("commands");
  for (const vehicle_sim::ReceivedCommand& command : a.commands()) {
    json.beginObject()
        .value("t_s", command.t_s)
        .value("t_monotonic_s", t0 + command.t_s)
        .value("from_system", static_cast<int>(command.from_system))
        .value("from_component", static_cast<int>(command.from_component))
        .value("target_system", static_cast<int>(command.command.target_system))
        .value("target_component", static_cast<int>(command.command.target_component))
        .value("command", static_cast<int>(command.command.command))
        .value("param1", static_cast<double>(command.command.param1))
        .value("param2", static_cast<double>(command.command.param2))
        .value("param3", static_cast<double>(command.command.param3))
        .value("addressed", command.addressed);
    if (command.addressed) json.value("result", px4::commandResultName(command.result));
    else json.null("result");
    json.endObject();
  }
  json.endArray();
  json.beginArray("mode_history");
  for (const vehicle_sim::ModeChange& m : a.modeHistory())
    json.beginObject()
        .value("t_s", m.t_s)
        .value("t_monotonic_s", t0 + m.t_s)
        .value("mode", px4::modeName(m.custom_mode))
        .value("armed", m.armed)
        .value("cause", m.cause)
        .endObject();
  json.endArray();
  json.beginArray("failsafes");
  for (const vehicle_sim::FailsafeEvent& f : a.failsafes())
    json.beginObject()
        .value("t_s", f.t_s)
        .value("t_monotonic_s", t0 + f.t_s)
        .value("since_setpoint_s", f.since_setpoint_s)
        .value("armed", f.armed)
        .endObject();
  json.endArray();
  if (a.failsafes().empty()) json.null("failsafe_after_setpoint_s");
  else json.value("failsafe_after_setpoint_s", a.failsafes().front().since_setpoint_s);
  json.beginArray("autopilot_texts");
  for (const vehicle_sim::StatusReport& text : a.statusReports())
    json.beginObject().value("t_s", text.t_s).value("severity", static_cast<int>(text.severity)).value("text", text.text).endObject();
  json.endArray();
  json.beginArray("texts_received");
  for (const vehicle_sim::ReceivedText& text : s.texts())
    json.beginObject()
        .value("t_s", text.t_s)
        .value("t_monotonic_s", t0 + text.t_s)
        .value("from_system", static_cast<int>(text.from_system))
        .value("from_component", static_cast<int>(text.from_component))
        .value("severity", static_cast<int>(text.severity))
        .value("text", text.text)
        .endObject();
  json.endArray();
  const std::vector<double>& rtt = s.timesyncRoundTrips_s();
  json.beginObject("timesync").value("replies", static_cast<std::uint64_t>(rtt.size()));
  if (rtt.empty()) {
    json.null("rtt_min_s").null("rtt_median_s").null("rtt_max_s");
  } else {
    json.value("rtt_min_s", *std::min_element(rtt.begin(), rtt.end()))
        .value("rtt_median_s", median(rtt))
        .value("rtt_max_s", *std::max_element(rtt.begin(), rtt.end()));
  }
  json.endObject();

  if (s.trackingStart_s()) json.value("tracking_start_s", *s.trackingStart_s()).value("tracking_start_monotonic_s", t0 + *s.trackingStart_s());
  else json.null("tracking_start_s").null("tracking_start_monotonic_s");
  json.beginObject("e_true");
  if (s.trueErrorSteps() > 0) json.value("mean_m", s.meanTrueError_m()).value("max_m", s.maxTrueError_m());
  else json.null("mean_m").null("max_m");
  json.value("steps", static_cast<std::int64_t>(s.trueErrorSteps())).value("over_s", s.options().flight_duration_s).endObject();
  const vehicle_sim::TouchdownReport& td = s.touchdown();
  if (td.reached) {
    // Named as coni fly's touchdown where the meaning is the same (reached, on_pad,
    // position_error_m, relative_speed_mps); its times are on this process's clocks.
    json.beginObject("touchdown")
        .value("reached", true)
        .value("t_s", td.t_s)
        .value("t_monotonic_s", t0 + td.t_s)
        .value("track_t_s", td.track_t_s)
        .value("position_error_m", td.position_error_m)
        .value("relative_speed_mps", td.speed_mps)
        .value("on_pad", td.on_pad)
        .value("soft", td.soft)
        .endObject();
  } else {
    json.null("touchdown");
  }
  json.beginObject("final")
      .value("mode", px4::modeName(a.customMode()))
      .value("armed", a.armed())
      .value("obeys_setpoints", a.obeysSetpoints())
      .value("failsafe", a.inFailsafe())
      .value("landed", a.landed())
      .value("held", s.held())
      .value("grounded", s.grounded());
  writeVector(json, "rel_true_p_N_m", s.simulator().trueRelativeState().p_N_m);
  json.endObject();
}

}  // namespace

int vehicleSimCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni vehicle-sim --link URL [--profile P] [--vehicle V] [--motion NAME --v V --omega W] [--start X,Y,Z] "
                      "[--duration S] [--ref REF.csv | --point X,Y,Z] [-o TRUTH.csv] [--json] [options]",
                      "Runs coni's simulator in wall-clock time as the systems a MAVLink link meets: PX4 in offboard\n"
                      "body-rate mode (system 1), the target vehicle's IMU (system 2) and the relative localisation's\n"
                      "ODOMETRY (system 3), with the profile's noise, latency and dropouts. Reports what it saw and the\n"
                      "e_true it measured; exit 0 whatever the flight did, 2 for bad input.");
  std::optional<std::string> link_text, motion, start, ref, point, truth_path;
  std::optional<double> stop_odometry_at_s, stop_target_imu_at_s, pilot_offboard_at_s, arming_refused_for_s, offboard_loss_timeout_s;
  double duration_s = 60.0;
  std::vector<std::string> injections;
  bool json_output = false, ack_once = false, no_forward = false;
  const auto point_check = [](const char* option) {
    return CLI::Validator([option](std::string& text) { return parsePointOption(option, text), std::string(); }, "");
  };
  command.option("--link", link_text, "URL", "the MAVLink link: udpin://IP:PORT, udpout://IP:PORT or serial://DEVICE:BAUD");
  command.option("--motion", motion, "NAME", "target motion: still, circle, s-curve, random, deck (default: the simulator config's, still)");
  command.option("--start", start, "X,Y,Z", "where the quadrotor is held relative to the target until setpoints are obeyed (default: the config's initial_position_N_m)")
      ->check(point_check("start"));
  command.option("--duration", duration_s, "S", "wall-clock seconds to run (default 60)")->check(inRange(0.0, 3600.0, "s", Interval::kOpenLow));
  command.option("--ref", ref, "REF.csv", "measure e_true against this reference from coni's 'coni: tracking' on (a landing: to touchdown)");
  command.option("--point", point, "X,Y,Z", "measure e_true against this point of N from coni's 'coni: tracking' on (20 s)")
      ->check(point_check("point"));
  command.option("-o", truth_path, "TRUTH.csv", "write the truth log (docs/vehicle-sim.md)");
  command.flag("--json", json_output, "print one JSON object");
  command.option("--pilot-offboard-at", pilot_offboard_at_s, "S", "a pilot switches to OFFBOARD and arms at S s (for coni onboard without --arm)");
  command.option("--arming-refused-for", arming_refused_for_s, "S", "arming refused (Preflight Fail) for S s after boot (default 2)");
  command.option("--offboard-loss-timeout", offboard_loss_timeout_s, "S", "COM_OF_LOSS_T: the failsafe after S s without a setpoint (default 1)");
  command.flag("--ack-once", ack_once, "ACK a mode change once (default: twice, as PX4 sometimes does)");
  command.flag("--no-forward", no_forward, "do not forward the mission computer's HEARTBEAT back (default: forwarded, as PX4 routes it)");
  command.option("--stop-odometry-at", stop_odometry_at_s, "S", "test hook: the relative ODOMETRY stops at S s")->check(inRange(0.0, 3600.0, "s"));
  command.option("--stop-target-imu-at", stop_target_imu_at_s, "S", "test hook: the target's IMU stops at S s")->check(inRange(0.0, 3600.0, "s"));
  command.option("--inject", injections, "KIND:RATE", "test hook: garbage, bad-checksum, wrong-system, stale-stamp or flood at RATE Hz");
  SimulatorOptions simulator;
  simulator.declare(command);
  if (!command.parse(argv, out)) return 0;
  if (!link_text) throw InputError("option '--link': required (udpin://IP:PORT, udpout://IP:PORT or serial://DEVICE:BAUD)");
  const link::LinkUrl url = link::parseLinkUrl(*link_text);
  if (ref && point) throw InputError("give at most one of --ref REF.csv and --point X,Y,Z");
  if (truth_path) requireOutputPath(*truth_path);

  std::vector<ConfigOverride> simulator_set = setOverrides(simulator.set);
  sim::SimulatorConfig simulator_config = loadSimulatorConfig(simulator, simulator_set);
  if (motion) {
    simulator_config.motion.type = *motion;
    validateConfig(simulator_config);
  }
  requireMotionOptionsRead(simulator, simulator_set, simulator_config.motion.type);

  vehicle_sim::VehicleSimOptions sim_options;
  sim_options.start_N_m = start ? parsePointOption("start", *start) : simulator_config.initial_position_N_m;
  sim_options.stop_odometry_at_s = stop_odometry_at_s.value_or(std::numeric_limits<double>::quiet_NaN());
  sim_options.stop_target_imu_at_s = stop_target_imu_at_s.value_or(std::numeric_limits<double>::quiet_NaN());
  std::unique_ptr<mpc::ReferenceWindow> window;
  std::string reference_fnv;
  std::optional<Eigen::Vector3d> point_N_m;
  if (point) {
    point_N_m = parsePointOption("point", *point);
    window = std::make_unique<mpc::FixedPointWindow>(*point_N_m);
    sim_options.flight_duration_s = sim::fixedPointRules().duration_s;
  } else if (ref) {
    const std::string text = readInputFile(*ref, kMaxCsvBytes);
    reference_fnv = fnv1a64Hex(text);
    Reference reference = parseReference(text, *ref);
    const sim::FlightRules rules = sim::fixedPlanRules(reference);
    sim_options.flight_duration_s = rules.duration_s;
    sim_options.landing = rules.stop_at_touchdown;
    window = std::make_unique<mpc::FixedPlanWindow>(std::move(reference));
  }
  sim_options.reference = window.get();
  const sim::FlightOptions flight_defaults;
  sim_options.pad_radius_m = flight_defaults.pad_radius_m;
  sim_options.touchdown_max_speed_mps = flight_defaults.touchdown_max_speed_mps;
  sim_options.keep_truth = truth_path.has_value();
  sim_options.forward_heartbeats = !no_forward;

  vehicle_sim::AutopilotConfig autopilot;
  // Each option checked as it is set, so that its error names it.
  const auto setAutopilot = [&](const char* option, const std::optional<double>& given, double& field) {
    field = given.value_or(field);
    try {
      validateConfig(autopilot);
    } catch (const InputError& error) {
      throw InputError(std::string("option '--") + option + "': " + error.what());
    }
  };
  setAutopilot("pilot-offboard-at", pilot_offboard_at_s, autopilot.pilot_offboard_at_s);
  setAutopilot("arming-refused-for", arming_refused_for_s, autopilot.arming_refused_after_boot_s);
  setAutopilot("offboard-loss-timeout", offboard_loss_timeout_s, autopilot.offboard_loss_timeout_s);
  autopilot.ack_mode_change_twice = !ack_once;

  vehicle_sim::RunOptions run_options;
  run_options.duration_s = duration_s;
  for (const std::string& text : injections) run_options.injections.push_back(vehicle_sim::parseInjection(text));
  run_options.seed = simulator_config.seed;

  vehicle_sim::VehicleSimulation simulation(simulator_config, autopilot, sim_options);
  link::Link link(url);
  g_stop = 0;
  struct sigaction action {};
  action.sa_handler = onVehicleSimStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const vehicle_sim::RunStats stats = vehicle_sim::run(simulation, link, run_options, &g_stop);

  JsonWriter json;
  json.beginObject();
  json.beginObject("inputs")
      .value("link", url.text)
      .value("profile", simulator.profile.value_or(sim::kDefaultSimulatorProfile))
      .value("vehicle", simulator_config.vehicle.name)
      .value("motion", simulator_config.motion.type);
  // As fly reports them: null for a motion that does not fly them.
  if (sim::motionReads(simulator_config.motion.type, "speed_mps")) json.value("v_mps", simulator_config.motion.speed_mps);
  else json.null("v_mps");
  if (sim::motionReads(simulator_config.motion.type, "yaw_rate_radps")) json.value("omega_radps", simulator_config.motion.yaw_rate_radps);
  else json.null("omega_radps");
  json.value("seed", simulator_config.seed);
  writeVector(json, "start_N_m", sim_options.start_N_m);
  json.value("duration_s", run_options.duration_s);
  if (ref) json.value("reference", *ref).value("reference_fnv1a64", reference_fnv);
  else json.null("reference").null("reference_fnv1a64");
  if (point_N_m) writeVector(json, "point_N_m", *point_N_m);
  else json.null("point_N_m");
  json.value("landing", sim_options.landing).value("forward_heartbeats", sim_options.forward_heartbeats);
  if (std::isnan(sim_options.stop_odometry_at_s)) json.null("stop_odometry_at_s");
  else json.value("stop_odometry_at_s", sim_options.stop_odometry_at_s);
  if (std::isnan(sim_options.stop_target_imu_at_s)) json.null("stop_target_imu_at_s");
  else json.value("stop_target_imu_at_s", sim_options.stop_target_imu_at_s);
  json.beginArray("injections");
  for (const vehicle_sim::Injection& injection : run_options.injections)
    json.beginObject().value("kind", vehicle_sim::injectionKindName(injection.kind)).value("rate_hz", injection.rate_hz).endObject();
  json.endArray();
  if (truth_path) json.value("truth_log", *truth_path);
  else json.null("truth_log");
  json.value("pad_radius_m", sim_options.pad_radius_m).value("touchdown_max_speed_mps", sim_options.touchdown_max_speed_mps);
  writeConfigJson(json, "autopilot", autopilot);
  json.beginObject("rates")
      .value("autopilot_imu_hz", sim_options.rates.autopilot_imu_hz)
      .value("attitude_hz", sim_options.rates.attitude_hz)
      .value("local_odometry_hz", sim_options.rates.local_odometry_hz)
      .value("timesync_hz", sim_options.rates.timesync_hz)
      .value("target_imu_hz", simulator_config.imu.rate_hz)
      .value("odometry_hz", simulator_config.localisation.rate_hz > 0.0 ? simulator_config.localisation.rate_hz
                                                                     : 1.0 / sim_options.measurement_period_s)
      .endObject();
  writeConfigJson(json, "simulator", simulator_config);
  json.endObject();
  writeReport(json, simulation, stats);
  json.endObject();
  if (truth_path) vehicle_sim::writeTruthLog(*truth_path, simulation.truth(), stats.start_monotonic_s, json.text());
  if (json_output) {
    out << json.text() << "\n";
  } else {
    char line[400];
    const vehicle_sim::Autopilot& a = simulation.autopilot();
    std::snprintf(line, sizeof line, "ran %.2f s wall-clock (%llu turns, %llu behind, at most %.4f s behind); final mode %s, %s\n",
                  stats.wall_s, static_cast<unsigned long long>(stats.loop_turns), static_cast<unsigned long long>(stats.behind_turns),
                  stats.max_behind_s, px4::modeName(a.customMode()).c_str(), a.armed() ? "armed" : "disarmed");
    out << line;
    std::snprintf(line, sizeof line, "received %llu setpoints, %zu commands; %zu failsafes\n",
                  static_cast<unsigned long long>(simulation.received().setpoints), a.commands().size(), a.failsafes().size());
    out << line;
    if (simulation.trueErrorSteps() > 0) {
      std::snprintf(line, sizeof line, "e_true: mean %.4f m, max %.4f m over %ld steps\n", simulation.meanTrueError_m(),
                    simulation.maxTrueError_m(), simulation.trueErrorSteps());
      out << line;
    }
    if (simulation.touchdown().reached) {
      const vehicle_sim::TouchdownReport& td = simulation.touchdown();
      std::snprintf(line, sizeof line, "touchdown at %.2f s of tracking, %.4f m from the pad centre at %.3f m/s\n", td.track_t_s,
                    td.position_error_m, td.speed_mps);
      out << line;
    }
  }
  return 0;
}

}  // namespace coni::cli
