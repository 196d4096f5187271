#include <cstdio>
#include <cmath>
#include <memory>
#include <sstream>

#include "coni/common/json.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/run_report.hpp"
#include "commands.hpp"
#include "scene_report.hpp"

namespace coni::cli {
namespace {

Eigen::Vector3d parsePoint(const std::string& text) {
  Eigen::Vector3d p;
  std::stringstream stream(text);
  std::string item;
  int i = 0;
  while (std::getline(stream, item, ',')) {
    if (i >= 3) break;
    char* end = nullptr;
    p(i) = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(p(i))) break;
    ++i;
  }
  if (i != 3 || std::getline(stream, item, ','))
    throw InputError("option '--point': expected X,Y,Z in metres in N, got '" + text + "'");
  return p;
}

}  // namespace

void writeFlightText(const sim::FlightMetrics& m, std::ostream& out);

int flyCommand(const std::vector<std::string>& argv, std::ostream& out) {
  std::vector<Option> options = {
      {"ref", "REF.csv", "fly a reference file (the fixed-plan scheme)"},
      {"point", "X,Y,Z", "hold a point of N (the fixed-point scheme), level, yaw 0"},
      {"motion", "NAME", "target motion: still, circle, s-curve, random, deck (default: the simulator config's, still)"},
      {"controller-config", "CONTROLLER.yaml", "controller YAML (coni controller-config prints every key)"},
      {"duration", "S", "simulated time (default: 20 s for a point, the reference plus 5 s, or 3 laps)"},
      {"o", "LOG.csv", "write the flight log"},
      {"scene", "SCENE.yaml", "check the flown (true) path's clearance to a scene, ring crossings per lap"},
      {"json", "", "print one JSON object"},
  };
  for (Option& option : simulatorOptions()) options.push_back(option);
  Arguments arguments("coni fly (--ref REF.csv | --point X,Y,Z) [--motion NAME --v V --omega W] [--controller-config CONTROLLER.yaml] [options]",
                      "Flies CoNi-MPC in closed loop against the world-frame simulation (rate loop, sensor noise\n"
                      "and IMU filter on, 100 Hz control) and reports the paper's tracking error. --set keys\n"
                      "starting with 'controller.' go to the controller config, the others to the simulator.",
                      options);
  if (!arguments.parseOrHelp(argv, out)) return 0;
  if (arguments.has("ref") == arguments.has("point")) throw InputError("give exactly one of --ref REF.csv and --point X,Y,Z");

  std::vector<ConfigOverride> controller_overrides;
  sim::SimulatorConfig simulator_config = loadSimulatorConfig(arguments, &controller_overrides);
  if (arguments.has("motion")) {
    simulator_config.motion.type = arguments.text("motion");
    simulator_config.validate();
  }
  const mpc::ControllerConfig controller_config = loadControllerConfig(arguments, controller_overrides);

  sim::FlightOptions flight;
  std::unique_ptr<mpc::ReferenceWindow> window;
  double lap_period_s = 0.0;
  sim::RunInputs inputs;
  if (arguments.has("point")) {
    inputs.scheme = "fixed-point";
    inputs.point_N_m = parsePoint(arguments.text("point"));
    window = std::make_unique<mpc::FixedPointWindow>(inputs.point_N_m);
    flight.duration_s = 20.0;
  } else {
    inputs.scheme = "fixed-plan";
    inputs.reference_path = arguments.text("ref");
    Reference reference = readReference(inputs.reference_path);
    inputs.reference_name = reference.name;
    const bool on_pad = !reference.periodic && reference.samples.back().p_N_m.norm() < 0.05;
    flight.duration_s = reference.periodic ? 3.0 * reference.duration_s : reference.duration_s + 5.0;
    flight.stop_at_touchdown = on_pad;
    if (reference.periodic) lap_period_s = reference.duration_s;
    window = std::make_unique<mpc::FixedPlanWindow>(std::move(reference));
  }
  flight.duration_s = arguments.number("duration", flight.duration_s);
  if (!(flight.duration_s > 0.0 && flight.duration_s <= 3600.0))
    throw InputError("option '--duration': must be in (0, 3600], got " + formatNumber(flight.duration_s));
  geometry::Scene scene;
  if (arguments.has("scene")) scene = geometry::loadScene(arguments.text("scene"));
  flight.keep_log = arguments.has("o") || arguments.has("scene");  // the scene check reads the true poses
  inputs.scene_path = arguments.text("scene");
  inputs.duration_s = flight.duration_s;
  inputs.simulator = simulator_config;
  inputs.controller = controller_config;
  const sim::FlightResult result = sim::fly(simulator_config, controller_config, *window, flight);
  if (arguments.has("o")) sim::writeFlightLog(arguments.text("o"), result.log, sim::runJson(inputs, result.metrics));
  std::vector<geometry::Pose> poses;
  for (const auto& row : result.log) poses.push_back({row.t_s, row.truth.p_N_m, row.truth.q_NB});
  bool scene_passed = true;
  if (arguments.has("json")) {
    JsonWriter json;
    json.beginObject();
    sim::writeRunInputsJson(json, inputs);
    sim::writeFlightMetricsJson(json, result.metrics);
    if (arguments.has("scene")) scene_passed = reportScene(scene, poses, lap_period_s, &json, out).empty();
    out << json.endObject().text() << "\n";
  } else {
    writeFlightText(result.metrics, out);
    if (arguments.has("scene")) scene_passed = reportScene(scene, poses, lap_period_s, nullptr, out).empty();
  }
  return scene_passed ? 0 : 1;
}

void writeFlightText(const sim::FlightMetrics& m, std::ostream& out) {
  char line[256];
  std::snprintf(line, sizeof line, "steps %d: mean error e %.4f m (max %.4f), true %.4f m (max %.4f)\n", m.steps,
                m.mean_error_m, m.max_error_m, m.mean_true_error_m, m.max_true_error_m);
  out << line;
  std::snprintf(line, sizeof line, "solver time: median %.1f us, p99 %.1f us, max %.1f us; fallbacks %d\n",
                m.solver_time_median_us, m.solver_time_p99_us, m.solver_time_max_us, m.fallbacks);
  out << line;
  out << "status:";
  for (int s = 0; s < mpc::kSolveStatusCount; ++s)
    if (m.status_counts[s] > 0) out << " " << mpc::solveStatusName(static_cast<mpc::SolveStatus>(s)) << " " << m.status_counts[s];
  out << "\n";
  if (m.ends_on_pad) {
    std::snprintf(line, sizeof line, "touchdown: %s at %.2f s, %.4f m from the pad centre, relative speed %.3f m/s\n",
                  m.touchdown.reached ? "reached" : "NOT reached", m.touchdown.time_s, m.touchdown.position_error_m,
                  m.touchdown.relative_speed_mps);
    out << line;
  }
}

}  // namespace coni::cli
