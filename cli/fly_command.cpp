#include <cstdio>
#include <cmath>
#include <memory>
#include <sstream>

#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/common/physics.hpp"
#include "coni/sim/run_report.hpp"
#include "coni/trajectories/check.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/study/single_flight.hpp"
#include "commands.hpp"
#include "flight_inputs.hpp"
#include "playback_page.hpp"
#include "scene_report.hpp"

namespace coni::cli {

void writeFlightText(const sim::FlightMetrics& m, std::ostream& out);
void writeModelText(const sim::SimulatorConfig& simulator, const onboard::OnboardConfig& controller, std::ostream& out);

int flyCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni fly (--ref REF.csv | --point X,Y,Z) [--motion NAME --v V --omega W] [--controller NAME] [--controller-config CONTROLLER.yaml] [options]",
                      "Flies CoNi-MPC in closed loop against the world-frame simulation (the profile's effects:\n"
                      "'paper' by default, the paper's sensor noise and IMU filter, 100 Hz control) and reports\n"
                      "the paper's tracking error and the flight's outcome. Exit 1 for a failed flight (diverged,\n"
                      "collision, ground strike, no or hard touchdown, most steps fell back) or mean e above\n"
                      "--fail-above. --set keys starting with 'controller.' go to the controller config, the\n"
                      "others to the simulator.");
  sim::FlightOptions flight;
  std::optional<std::string> ref, point, motion, scene_path, log_path, page_path;
  std::optional<double> duration_s;
  double fail_above = 0.30;
  bool json_output = false, force = false;
  command.option("--ref", ref, "REF.csv", "fly a reference file (the fixed-plan scheme)");
  command.option("--point", point, "X,Y,Z", "hold a point of N (the fixed-point scheme), level, yaw 0")
      ->check(CLI::Validator([](std::string& text) { return parsePointOption("point", text), std::string(); }, ""));
  command.option("--motion", motion, "NAME", "target motion: still, circle, s-curve, random, deck (default: the simulator config's, still)");
  command.option("--duration", duration_s, "S", "simulated time (default: 20 s for a point, the reference plus 5 s, or 3 laps)")
      ->check(mustBe("in [" + formatNumber(flight.control_period_s) + ", 3600] s (at least one control step)",
                     [&flight](double s) { return s >= flight.control_period_s && s <= 3600.0; }));
  command.option("-o", log_path, "LOG.csv", "write the flight log");
  command.option("--scene", scene_path, "SCENE.yaml", "check the flown (true) path's clearance to a scene, ring crossings per lap");
  command.flag("--json", json_output, "print one JSON object");
  command.option("--fail-above", fail_above, "M", "a flight whose mean error e is above M fails, exit 1 (default 0.30 m, the paper's)")
      ->check(inRange(0.0, 100.0, "m", Interval::kOpenLow));
  command.flag("--force", force, "fly a reference that fails coni check against the controller's limits, or a thrust bound the vehicle cannot give");
  command.option("--playback", page_path, "FLIGHT.html", "write the flight's playback page (coni playback)");
  ControllerOptions controller;
  controller.declare(command);
  SimulatorOptions simulator;
  simulator.declare(command);
  if (!command.parse(argv, out)) return 0;
  if (ref.has_value() == point.has_value()) throw InputError("give exactly one of --ref REF.csv and --point X,Y,Z");
  // The outputs before the flight: a folder or a device, or one file named twice, is refused
  // before minutes of flying, not after (the page would overwrite the log).
  for (const std::optional<std::string>* path : {&log_path, &page_path})
    if (*path) requireOutputPath(**path);
  requireDistinctOutputs({{"-o", log_path.value_or("")}, {"--playback", page_path.value_or("")}});

  study::FlightRequest request;
  request.reference_path = ref;
  if (point) request.point_N_m = parsePointOption("point", *point);
  request.motion = motion;
  request.duration_s = duration_s;
  request.scene_path = scene_path;
  request.force = force;
  request.keep_log = log_path || scene_path || page_path;  // the scene check reads the true poses
  request.simulator = simulator;
  request.set = setOverrides(simulator.set);
  request.controller_preset = controller.preset;
  request.controller_config = controller.config_file;
  const study::PlannedFlight plan = study::planFlight(request);
  const sim::RunInputs& inputs = plan.inputs;
  flight = plan.options;
  const double lap_period_s = plan.lap_period_s;
  const geometry::Scene scene = plan.scene ? *plan.scene : geometry::Scene{};
  const Reference& flown_reference = plan.reference;
  const sim::SimulatorConfig& simulator_config = plan.simulator;
  const onboard::OnboardConfig& onboard_config = plan.controller;
  const sim::FlightResult result = study::flyPlanned(plan);
  if (log_path) sim::writeFlightLog(*log_path, result.log, sim::runJson(inputs, result.metrics));
  if (page_path) writeFlightPage(*page_path, log_path.value_or("coni fly"), result, inputs, flown_reference, scene);
  std::vector<geometry::Pose> poses;
  for (const auto& row : result.log) poses.push_back({row.t_s, row.truth.p_N_m, row.truth.q_NB});
  bool scene_passed = true;
  const sim::FlightMetrics& m = result.metrics;
  const bool flight_ok = sim::flightSucceeded(m.outcome.outcome);
  const bool error_ok = std::isfinite(m.mean_error_m) && m.mean_error_m <= fail_above;
  if (json_output) {
    JsonWriter json;
    json.beginObject();
    sim::writeRunInputsJson(json, inputs);
    sim::writeFlightMetricsJson(json, m);
    json.value("fail_above_m", fail_above).value("error_passed", error_ok);
    if (scene_path) scene_passed = reportScene(scene, poses, flight.stop_at_touchdown, lap_period_s, &json, out).empty();
    json.value("passed", flight_ok && error_ok && scene_passed);
    out << json.endObject().text() << "\n";
  } else {
    writeModelText(simulator_config, onboard_config, out);
    writeFlightText(m, out);
    if (scene_path) scene_passed = reportScene(scene, poses, flight.stop_at_touchdown, lap_period_s, nullptr, out).empty();
    if (!error_ok && !std::isfinite(m.mean_error_m)) {
      out << "FAILED: mean error e not measurable: no finite estimate reached the controller\n";
    } else if (!error_ok) {
      char line[200];
      std::snprintf(line, sizeof line, "FAILED: mean error e %.4f m above --fail-above %.2f m\n", m.mean_error_m, fail_above);
      out << line;
    }
  }
  return flight_ok && error_ok && scene_passed ? 0 : 1;
}

void writeFlightText(const sim::FlightMetrics& m, std::ostream& out) {
  char line[512];
  std::snprintf(line, sizeof line, "outcome: %s%s at %.2f s: %s\n", sim::flightOutcomeName(m.outcome.outcome),
                sim::flightSucceeded(m.outcome.outcome) ? "" : " (FAILED)", m.outcome.time_s, m.outcome.reason.c_str());
  out << line;
  if (std::isfinite(m.mean_error_m))
    std::snprintf(line, sizeof line,
                  "steps %d: mean error e %.4f m (max %.4f), true %.4f m (max %.4f); the controller's x0 %.4f m (max %.4f)\n",
                  m.steps, m.mean_error_m, m.max_error_m, m.mean_true_error_m, m.max_true_error_m, m.mean_x0_error_m,
                  m.max_x0_error_m);
  else  // no finite measurement reached the controller: e is not measurable (null in --json)
    std::snprintf(line, sizeof line, "steps %d: mean error e n/a (no finite measurement), true %.4f m (max %.4f)\n", m.steps,
                  m.mean_true_error_m, m.max_true_error_m);
  out << line;
  std::snprintf(line, sizeof line,
                "onboard time per period: median %.1f us (inputs %.1f, step %.1f), p99 %.1f us, max %.1f us; of the step, the "
                "MPC's solve: median %.1f us, p99 %.1f us, max %.1f us (its feedback from x0 to the command: median %.1f us, "
                "p99 %.1f us); fallbacks %d\n",
                m.cost.period_us.median, m.cost.input_us.median, m.cost.step_us.median, m.cost.period_us.p99,
                m.cost.period_us.max, m.solver_time_median_us, m.solver_time_p99_us, m.solver_time_max_us,
                m.solver_feedback_us.median, m.solver_feedback_us.p99, m.fallbacks);
  out << line;
  out << "status:";
  for (int s = 0; s < mpc::kSolveStatusCount; ++s)
    if (m.status_counts[s] > 0) out << " " << mpc::solveStatusName(static_cast<mpc::SolveStatus>(s)) << " " << m.status_counts[s];
  out << "\n";
  if (m.ends_on_pad || m.touchdown.reached) {
    std::snprintf(line, sizeof line, "touchdown: %s at %.2f s, %.4f m from the pad centre, relative speed %.3f m/s\n",
                  !m.touchdown.reached ? "NOT reached" : m.touchdown.on_pad ? "reached" : "OFF THE PAD", m.touchdown.time_s,
                  m.touchdown.position_error_m, m.touchdown.relative_speed_mps);
    out << line;
  }
  if (m.estimator.enabled) {
    const auto& c = m.estimator.counts;
    std::snprintf(line, sizeof line,
                  "estimator: %d of %d steps on it, %ld measurements accepted, %ld rejected (%d outliers arrived), %ld resets\n",
                  m.estimator.estimator_steps, m.steps, c.measurements_accepted, c.measurements_rejected,
                  m.estimator.outliers_arrived, c.resets);
    out << line;
  }
  if (m.faults.any) {
    std::snprintf(line, sizeof line, "faults: %.2f to %.2f s, %d steps; worst true error %.4f m; recovered %s\n",
                  m.faults.first_start_s, m.faults.last_end_s, m.faults.fault_steps, m.faults.worst_true_error_m,
                  std::isfinite(m.faults.recovery_s) ? (std::to_string(m.faults.recovery_s) + " s after").c_str() : "NOT");
    out << line;
  }
}

void writeModelText(const sim::SimulatorConfig& simulator, const onboard::OnboardConfig& controller, std::ostream& out) {
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(controller, simulator.vehicle);
  const Eigen::Vector3d drag = onboard::modelledRotorDrag_B_per_s(controller, modelled);
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "'" + a temporary string.
  std::string line = "vehicle: ";
  line += simulator.vehicle.name;
  line += "; the controller models ";
  if (controller.model.modelsFlownVehicle()) {
    line += "it";
  } else {
    line += "'";
    line += modelled.name;
    line += "' (a deliberate model error)";
  }
  line += ", rotor drag ";
  if (drag.any()) {
    line += "(";
    line += formatNumber(drag.x());
    line += ", ";
    line += formatNumber(drag.y());
    line += ", ";
    line += formatNumber(drag.z());
    line += ") 1/s";
  } else {
    line += "none";
  }
  out << line << "\n";
}

}  // namespace coni::cli
