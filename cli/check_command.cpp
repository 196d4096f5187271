#include <cstdio>

#include "coni/common/json.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/check.hpp"
#include "scene_report.hpp"
#include "commands.hpp"

namespace coni::cli {

int checkCommand(const std::vector<std::string>& argv, std::ostream& out) {
  Arguments arguments("coni check (REF.csv | LOG.csv) [limits] [--scene SCENE.yaml] [--json]",
                      "Checks a reference file against the controller's limits: speed, acceleration, thrust\n"
                      "range, roll/pitch and yaw rates. Thrust and rate limits default to the paper's bounds;\n"
                      "speed and acceleration to those the reference was authored under. With --scene, also the\n"
                      "quadrotor's clearance to every ring and box along it (for a flight log: along the flown,\n"
                      "true path). Exit 1 on any violation.",
                      {{"scene", "SCENE.yaml", "check clearance against a scene (docs/scene.md)"},
                       {"margin", "M", "clearance margin (default: the scene's, 0.05 m)"},{"max-speed", "MPS", "speed limit (default: the reference's own, else none)"},
                       {"max-accel", "MPS2", "acceleration limit (default: the reference's own, else none)"},
                       {"thrust-min", "MPS2", "lowest thrust (default 2)"},
                       {"thrust-max", "MPS2", "highest thrust (default 20)"},
                       {"max-rate-xy", "RADPS", "roll and pitch rate limit, per axis (default 3.14)"},
                       {"max-rate-z", "RADPS", "yaw rate limit (default 3.14)"},
                       {"json", "", "print one JSON object"}});
  if (!arguments.parseOrHelp(argv, out, 1, "one REF.csv or LOG.csv")) return 0;
  const std::string path = arguments.positional()[0];
  geometry::Scene scene;
  if (arguments.has("scene")) {
    scene = geometry::loadScene(arguments.text("scene"));
    scene.margin_m = arguments.number("margin", scene.margin_m);
  }
  if (sim::looksLikeFlightLog(path)) {
    if (!arguments.has("scene")) throw InputError(path + ": a flight log is checked against a scene: give --scene SCENE.yaml");
    std::vector<geometry::Pose> poses;
    for (const auto& p : sim::readFlightLogPoses(path)) poses.push_back({p.t_s, p.p_N_m, p.q_NB});
    JsonWriter json;
    if (arguments.has("json")) json.beginObject().value("log", path);
    const auto failures = reportScene(scene, poses, 0.0, arguments.has("json") ? &json : nullptr, out);
    if (arguments.has("json")) out << json.value("feasible", failures.empty()).endObject().text() << "\n";
    return failures.empty() ? 0 : 1;
  }
  const Reference reference = readReference(path);
  std::vector<geometry::Pose> poses;
  for (const auto& s : reference.samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
  trajectories::CheckLimits limits;
  limits.max_speed_mps = arguments.number("max-speed", reference.max_speed_mps);
  limits.max_accel_mps2 = arguments.number("max-accel", reference.max_accel_mps2);
  limits.thrust_min_mps2 = arguments.number("thrust-min", limits.thrust_min_mps2);
  limits.thrust_max_mps2 = arguments.number("thrust-max", limits.thrust_max_mps2);
  limits.max_rate_xy_radps = arguments.number("max-rate-xy", limits.max_rate_xy_radps);
  limits.max_rate_z_radps = arguments.number("max-rate-z", limits.max_rate_z_radps);
  const trajectories::CheckReport report = trajectories::checkReference(reference, limits);

  const std::pair<const char*, const trajectories::ValueAt*> rows[] = {
      {"max_speed_mps", &report.max_speed_mps},         {"max_accel_mps2", &report.max_accel_mps2},
      {"thrust_min_mps2", &report.thrust_min_mps2},     {"thrust_max_mps2", &report.thrust_max_mps2},
      {"max_rate_xy_radps", &report.max_rate_xy_radps}, {"max_rate_z_radps", &report.max_rate_z_radps}};
  if (arguments.has("json")) {
    JsonWriter json;
    json.beginObject().value("reference", arguments.positional()[0]).value("feasible", report.feasible());
    for (const auto& [name, value] : rows) json.value(name, value->value);
    json.beginObject("time_s");
    for (const auto& [name, value] : rows) json.value(name, value->time_s);
    json.endObject();
    json.beginArray("violations");
    for (const auto& v : report.violations)
      json.beginObject().value("limit", v.limit).value("time_s", v.time_s).value("value", v.value).value("bound", v.bound).endObject();
    json.endArray();
    bool scene_ok = true;
    if (arguments.has("scene")) scene_ok = reportScene(scene, poses, 0.0, &json, out).empty();
    json.value("scene_passed", scene_ok).endObject();
    out << json.text() << "\n";
    return report.feasible() && scene_ok ? 0 : 1;
  } else {
    char line[200];
    for (const auto& [name, value] : rows) {
      std::snprintf(line, sizeof line, "%-18s %9.4f  at t = %.2f s\n", name, value->value, value->time_s);
      out << line;
    }
    for (const auto& v : report.violations) {
      std::snprintf(line, sizeof line, "violation: %s %.4g at t = %.3f s beyond %.4g\n", v.limit.c_str(), v.value, v.time_s, v.bound);
      out << line;
    }
    out << (report.feasible() ? "feasible\n" : "INFEASIBLE\n");
    if (arguments.has("scene")) return reportScene(scene, poses, 0.0, nullptr, out).empty() && report.feasible() ? 0 : 1;
  }
  return report.feasible() ? 0 : 1;
}

}  // namespace coni::cli
