#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/check.hpp"
#include "scene_report.hpp"
#include "coni/vehicles/vehicle.hpp"
#include "commands.hpp"

namespace coni::cli {
namespace {

const trajectories::CheckLimits kLimitsShape;  // names the limits' fields for their declared ranges

// A limit of 0 means none: null in the JSON.
void limitValue(JsonWriter& json, const char* key, double value) {
  if (value > 0.0) json.value(key, value);
  else json.null(key);
}

}  // namespace

int checkCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni check (REF.csv | LOG.csv) [limits] [--scene SCENE.yaml] [--json]",
                      "Checks a reference file against the controller's limits: speed, acceleration, thrust\n"
                      "range, roll/pitch and yaw rates at every sample, and the rates its attitude column implies\n"
                      "between samples (and across a lap's seam); and that its columns agree (position with\n"
                      "velocity, velocity with acceleration, attitude with the rates, thrust with acceleration).\n"
                      "Thrust and rate limits default to the vehicle's (--vehicle; the paper's by default); speed and\n"
                      "acceleration to those\n"
                      "the reference was authored under. With --scene, also the quadrotor's clearance to every\n"
                      "ring and box along it (for a flight log: along the flown, true path). Exit 1 on any\n"
                      "violation or inconsistency.");
  std::string path;
  std::optional<std::string> scene_path, vehicle_name;
  std::optional<double> margin, max_speed, max_accel, thrust_min, thrust_max, rate_xy, rate_z;
  bool json_output = false;
  command.positional("REF.csv", path, "a reference file, or a flight log (checked against --scene)", "one REF.csv or LOG.csv");
  command.option("--scene", scene_path, "SCENE.yaml", "check clearance against a scene (docs/scene.md)");
  command.option("--margin", margin, "M", "clearance margin (default: the scene's, 0.05 m)")->check(inRange(0.0, 1.0, "m"));
  command.option("--max-speed", max_speed, "MPS", "speed limit, 0 for none (default: the reference's own, else none)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.max_speed_mps, "m/s"));
  command.option("--max-accel", max_accel, "MPS2", "acceleration limit, 0 for none (default: the reference's own)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.max_accel_mps2, "m/s^2"));
  command.option("--vehicle", vehicle_name, "V.yaml", "the vehicle whose limits apply: paper (the default), realistic or a vehicle YAML");
  command.option("--thrust-min", thrust_min, "MPS2", "lowest thrust (default: the vehicle's, 2 for paper)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.thrust_min_mps2, "m/s^2"));
  command.option("--thrust-max", thrust_max, "MPS2", "highest thrust, above --thrust-min (default: the vehicle's, 19.9 for paper)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.thrust_max_mps2, "m/s^2"));
  command.option("--max-rate-xy", rate_xy, "RADPS", "roll and pitch rate limit per axis (default: the vehicle's, 3.14)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.max_rate_xy_radps, "rad/s"));
  command.option("--max-rate-z", rate_z, "RADPS", "yaw rate limit (default: the vehicle's, 3.14)")
      ->check(declaredRange(kLimitsShape, kLimitsShape.max_rate_z_radps, "rad/s"));
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (vehicle_name && vehicle_name->empty()) throw InputError("--vehicle: empty value");
  const vehicles::VehicleDescription vehicle = vehicles::loadVehicle(vehicle_name.value_or(vehicles::kDefaultVehicle));
  trajectories::CheckLimits limits;
  limits.thrust_min_mps2 = thrust_min.value_or(vehicle.limits.thrust_min_mps2);
  limits.thrust_max_mps2 = thrust_max.value_or(vehicle.limits.thrust_max_mps2);
  if (!(limits.thrust_min_mps2 < limits.thrust_max_mps2))
    throw InputError("options '--thrust-min " + formatNumber(limits.thrust_min_mps2) + "' and '--thrust-max " +
                     formatNumber(limits.thrust_max_mps2) + "': the lowest thrust must be below the highest");
  limits.max_rate_xy_radps = rate_xy.value_or(vehicle.limits.rate_max_xy_radps);
  limits.max_rate_z_radps = rate_z.value_or(vehicle.limits.rate_max_z_radps);

  geometry::Scene scene;
  const bool with_scene = scene_path.has_value();
  if (with_scene) {
    scene = geometry::loadScene(*scene_path);
    if (margin) scene.margin_m = *margin;
  }
  auto echoScene = [&](JsonWriter& json) {
    if (with_scene) json.value("scene", *scene_path).value("margin_m", scene.margin_m);
    else json.null("scene").null("margin_m");
  };
  // Read once, told apart by a look ahead: a pipe (/dev/stdin) gives its bytes once. A log is
  // streamed (its row limit refuses a huge one early); a reference is read whole.
  InputLines input(path, kMaxCsvBytes);
  if (input.startsWith(std::string("# format: ") + sim::kFlightLogFormat + "\n")) {
    if (!with_scene) throw InputError(path + ": a flight log is checked against a scene: give --scene SCENE.yaml");
    std::vector<geometry::Pose> poses;
    for (const auto& p : sim::readFlightLogPoses(input, path)) poses.push_back({p.t_s, p.p_N_m, p.q_NB});
    JsonWriter json;
    if (json_output) {
      json.beginObject().value("log", path);
      echoScene(json);
    }
    // A log ends where its flight ended: one ending on the landing target touched down there
    // (coni fly judged whether the flight should have: its outcome is in the log's run line).
    const auto failures = reportScene(scene, poses, true, 0.0, json_output ? &json : nullptr, out);
    if (json_output) out << json.value("scene_passed", failures.empty()).value("feasible", failures.empty()).endObject().text() << "\n";
    return failures.empty() ? 0 : 1;
  }
  const Reference reference = parseReference(input.rest(), path);
  std::vector<geometry::Pose> poses;
  for (const auto& s : reference.samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
  limits.max_speed_mps = max_speed.value_or(reference.max_speed_mps);
  limits.max_accel_mps2 = max_accel.value_or(reference.max_accel_mps2);
  try {
    validateConfig(limits);
  } catch (const InputError& error) {  // a header's limit out of range
    throw InputError(path + ": " + error.what());
  }
  const trajectories::CheckReport report = trajectories::checkReference(reference, limits);

  const std::pair<const char*, const trajectories::ValueAt*> rows[] = {
      {"max_speed_mps", &report.max_speed_mps},
      {"max_accel_mps2", &report.max_accel_mps2},
      {"thrust_min_mps2", &report.thrust_min_mps2},
      {"thrust_max_mps2", &report.thrust_max_mps2},
      {"max_rate_xy_radps", &report.max_rate_xy_radps},
      {"max_rate_z_radps", &report.max_rate_z_radps},
      {"attitude_rate_xy_radps", &report.attitude_rate_xy_radps},
      {"attitude_rate_z_radps", &report.attitude_rate_z_radps}};
  const auto& bad = report.inconsistency;
  if (json_output) {
    JsonWriter json;
    json.beginObject().value("reference", path);
    json.beginObject("limits");
    limitValue(json, "max_speed_mps", limits.max_speed_mps);
    limitValue(json, "max_accel_mps2", limits.max_accel_mps2);
    json.value("thrust_min_mps2", limits.thrust_min_mps2)
        .value("thrust_max_mps2", limits.thrust_max_mps2)
        .value("max_rate_xy_radps", limits.max_rate_xy_radps)
        .value("max_rate_z_radps", limits.max_rate_z_radps)
        .endObject();
    echoScene(json);
    json.value("feasible", report.feasible());
    for (const auto& [name, value] : rows) json.value(name, value->value);
    json.beginObject("time_s");
    for (const auto& [name, value] : rows) json.value(name, value->time_s);
    json.endObject();
    json.beginArray("violations");
    for (const auto& v : report.violations)
      json.beginObject().value("limit", v.limit).value("time_s", v.time_s).value("value", v.value).value("bound", v.bound).endObject();
    json.endArray();
    json.value("consistent", !bad.has_value());
    if (bad)
      json.beginObject("inconsistency")
          .value("columns", bad->what)
          .value("row", bad->row)
          .value("time_s", bad->time_s)
          .value("residual", bad->residual)
          .value("tolerance", bad->tolerance)
          .value("seam", bad->seam)
          .endObject();
    else
      json.null("inconsistency");
    bool scene_ok = true;
    if (with_scene) {
      scene_ok = reportScene(scene, poses, !reference.periodic, 0.0, &json, out).empty();
      json.value("scene_passed", scene_ok);
    } else {
      json.null("scene_passed");  // no scene was checked
    }
    json.endObject();
    out << json.text() << "\n";
    return report.feasible() && scene_ok ? 0 : 1;
  }
  char line[300];
  for (const auto& [name, value] : rows) {
    std::snprintf(line, sizeof line, "%-22s %9.4f  at t = %.2f s\n", name, value->value, value->time_s);
    out << line;
  }
  for (const auto& v : report.violations) {
    std::snprintf(line, sizeof line, "violation: %s %.4g at t = %.3f s beyond %.4g\n", v.limit.c_str(), v.value, v.time_s, v.bound);
    out << line;
  }
  if (bad) {
    std::snprintf(line, sizeof line,
                  "inconsistent: the %s columns disagree %s at row %d (t = %.3f s): residual %.4g, tolerance %.4g\n",
                  bad->what.c_str(), bad->seam ? "across the periodic seam" : "with the previous row", bad->row, bad->time_s,
                  bad->residual, bad->tolerance);
    out << line;
  }
  out << (report.feasible() ? "feasible\n" : "INFEASIBLE\n");
  if (with_scene) return reportScene(scene, poses, !reference.periodic, 0.0, nullptr, out).empty() && report.feasible() ? 0 : 1;
  return report.feasible() ? 0 : 1;
}

}  // namespace coni::cli
