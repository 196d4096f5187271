#include <cstdio>

#include "coni/common/json.hpp"
#include "coni/trajectories/spec.hpp"
#include "commands.hpp"

namespace coni::cli {

int authorCommand(const std::vector<std::string>& argv, std::ostream& out) {
  Arguments arguments("coni author SPEC.yaml -o REF.csv [--set KEY=VALUE ...] [--json]",
                      "Authors a relative trajectory: MINCO minimum jerk under the spec's limits, then\n"
                      "differential flatness for attitude, thrust and body rates, written as a reference file\n"
                      "(docs/trajectory-spec.md, docs/reference-format.md). Nothing is written on an error.",
                      {{"o", "REF.csv", "the reference file to write"},
                       {"set", "KEY=VALUE", "override a spec field, e.g. --set start.position=[-3.3,0,2]", true},
                       {"json", "", "print one JSON object"}});
  if (!arguments.parseOrHelp(argv, out, 1, "one SPEC.yaml")) return 0;
  if (!arguments.has("o")) throw InputError("option '-o REF.csv' is required");
  const std::string spec_path = arguments.positional()[0], output = arguments.text("o");

  std::vector<ConfigOverride> overrides;
  std::string origin = spec_path;
  for (const std::string& text : arguments.all("set")) {
    overrides.push_back(parseConfigOverride(text));
    origin += " --set " + text;
  }
  const trajectories::TrajectorySpec spec = trajectories::loadSpec(spec_path, overrides);
  trajectories::AuthorResult result;
  try {
    result = trajectories::author(spec, origin);
  } catch (const InputError& error) {
    throw InputError(spec_path + ": " + error.what());
  }
  writeReference(output, result.reference);

  const minco::PlanInfo& info = result.plan.info;
  const minco::TrajectoryExtrema& e = info.extrema;
  if (arguments.has("json")) {
    JsonWriter json;
    json.beginObject()
        .value("name", spec.name)
        .value("output", output)
        .value("pieces", result.plan.trajectory.pieces())
        .value("duration_s", result.plan.trajectory.duration())
        .value("samples", static_cast<std::int64_t>(result.reference.samples.size()))
        .value("status", minco::planStatusName(info.status))
        .value("iterations", info.iterations)
        .value("stretch_rounds", info.stretch_rounds)
        .value("solve_time_s", info.solve_time_s)
        .value("energy", info.energy)
        .value("max_speed_mps", e.speed_mps.value)
        .value("max_accel_mps2", e.accel_mps2.value)
        .value("max_horizontal_speed_mps", e.horizontal_speed_mps.value)
        .value("max_vertical_speed_mps", e.vertical_speed_mps.value);
    json.beginArray("durations_s");
    for (double d : result.plan.trajectory.durations()) json.value("", d);
    json.endArray().endObject();
    out << json.text() << "\n";
    return 0;
  }
  char line[256];
  std::snprintf(line, sizeof line, "%s: %d pieces, %.3f s, %zu samples -> %s\n", spec.name.c_str(),
                result.plan.trajectory.pieces(), result.plan.trajectory.duration(), result.reference.samples.size(),
                output.c_str());
  out << line;
  std::snprintf(line, sizeof line, "optimiser: %s after %d iterations, %d stretch rounds, %.1f ms; jerk energy %.4g\n",
                minco::planStatusName(info.status), info.iterations, info.stretch_rounds, 1e3 * info.solve_time_s,
                info.energy);
  out << line;
  std::snprintf(line, sizeof line, "max speed %.3f m/s at %.2f s, max accel %.3f m/s^2 at %.2f s\n", e.speed_mps.value,
                e.speed_mps.time_s, e.accel_mps2.value, e.accel_mps2.time_s);
  out << line;
  return 0;
}

}  // namespace coni::cli
