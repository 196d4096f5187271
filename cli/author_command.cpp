#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/trajectories/spec.hpp"
#include "commands.hpp"

namespace coni::cli {
namespace {

// Progress on a terminal: one line on stderr, rewritten in place, only once a step has run
// for a second and only when stderr is a terminal (never in pipes, logs or tests).
class ProgressLine {
 public:
  ProgressLine() : enabled_(isatty(STDERR_FILENO) == 1), started_(std::chrono::steady_clock::now()) {}
  ~ProgressLine() { clear(); }
  void show(const trajectories::AuthorProgress& progress) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - started_).count();
    if (elapsed < 1.0 || std::chrono::duration<double>(now - last_).count() < 0.1) return;
    last_ = now;
    std::fprintf(stderr, "\r\033[Kconi author: %s (%d), %.1f s", progress.stage.c_str(), progress.iterations, elapsed);
    std::fflush(stderr);
    shown_ = true;
  }
  void clear() {
    if (shown_) std::fprintf(stderr, "\r\033[K"), std::fflush(stderr);
    shown_ = false;
  }

 private:
  bool enabled_, shown_ = false;
  std::chrono::steady_clock::time_point started_, last_;
};

}  // namespace

int authorCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni author SPEC.yaml -o REF.csv [--set KEY=VALUE ...] [--accept-unconverged] [--json]",
                      "Authors a relative trajectory: MINCO minimum jerk under the spec's limits (speed,\n"
                      "acceleration, thrust range, body rates), a continuous yaw, then differential flatness for\n"
                      "attitude, thrust and body rates, written as a reference file that passes `coni check`\n"
                      "(docs/trajectory-spec.md, docs/reference-format.md). Nothing is written on an error.\n"
                      "Exit 1 when the optimiser did not converge (unless --accept-unconverged).");
  std::string spec_path;
  std::optional<std::string> output_option;
  std::vector<std::string> set;
  bool accept_unconverged = false, json_output = false;
  command.positional("SPEC.yaml", spec_path, "the trajectory spec (docs/trajectory-spec.md)", "one SPEC.yaml");
  command.option("-o", output_option, "REF.csv", "the reference file to write");
  command.option("--set", set, "KEY=VALUE", "override a spec field, e.g. --set start.position=[-3.3,0,2]");
  command.flag("--accept-unconverged", accept_unconverged, "write the optimiser's last iterate (made feasible) even if it did not converge");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!output_option) throw InputError("option '-o REF.csv' is required");
  const std::string& output = *output_option;
  requireOutputPath(output);  // before the (long) optimisation
  requireDistinctOutputs({{"SPEC", spec_path}, {"-o", output}});  // the reference written over its own spec

  std::vector<ConfigOverride> overrides;
  std::string origin = spec_path;
  for (const std::string& text : set) {
    overrides.push_back(parseConfigOverride(text));
    origin += " --set " + text;
  }
  const trajectories::TrajectorySpec spec = trajectories::loadSpec(spec_path, overrides);
  trajectories::AuthorResult result;
  {
    ProgressLine progress;
    trajectories::AuthorOptions options;
    options.progress = [&](const trajectories::AuthorProgress& p) { progress.show(p); };
    try {
      result = trajectories::author(spec, origin, options);
    } catch (const InputError& error) {
      progress.clear();
      throw InputError(spec_path + ": " + error.what());
    }
  }
  const minco::PlanInfo& info = result.plan.info;
  const bool converged = info.status != minco::PlanStatus::kNotConverged;
  const bool written = converged || accept_unconverged;
  if (written) writeReference(output, result.reference);
  for (const std::string& warning : result.warnings) std::cerr << "coni author: warning: " << warning << "\n";
  if (!converged)
    std::cerr << "coni author: " << spec_path << ": the optimiser did not converge: " << info.solver_message
              << (accept_unconverged ? " (its iterate, made feasible, was written: --accept-unconverged)"
                                     : " (nothing written; --accept-unconverged writes its iterate, made feasible)")
              << "\n";

  const minco::TrajectoryExtrema& e = info.extrema;
  const trajectories::CheckReport& check = result.check;
  if (json_output) {
    JsonWriter json;
    json.beginObject().value("spec", spec_path);
    json.beginArray("set");
    for (const std::string& text : set) json.value("", text);
    json.endArray();
    json.value("accept_unconverged", accept_unconverged).value("name", spec.name);
    if (written) json.value("output", output);
    else json.null("output");  // not written
    json.value("pieces", result.plan.trajectory.pieces())
        .value("duration_s", result.plan.trajectory.duration())
        .value("samples", static_cast<std::int64_t>(result.reference.samples.size()))
        .value("status", minco::planStatusName(info.status))
        .value("converged", converged)
        .value("solver_message", info.solver_message)
        .value("iterations", info.iterations)
        .value("outer_iterations", info.outer_iterations)
        .value("evaluations", info.evaluations)
        .value("stretch_rounds", info.stretch_rounds)
        .value("stretch_factor", info.stretch_factor)
        .value("yaw_blends", result.yaw_blends)
        .value("solve_time_s", info.solve_time_s)
        .value("energy", info.energy)
        .value("max_speed_mps", e.speed_mps.value)
        .value("max_accel_mps2", e.accel_mps2.value)
        .value("max_horizontal_speed_mps", e.horizontal_speed_mps.value)
        .value("max_vertical_speed_mps", e.vertical_speed_mps.value)
        .value("thrust_min_mps2", e.thrust_min_mps2.value)
        .value("thrust_max_mps2", e.thrust_max_mps2.value)
        .value("max_tilt_rate_radps", e.tilt_rate_radps.value)
        .value("max_rate_xy_radps", check.max_rate_xy_radps.value)
        .value("max_rate_z_radps", check.max_rate_z_radps.value);
    json.beginArray("binding");
    for (const minco::BindingLimit& b : info.binding)
      json.beginObject().value("limit", b.field).value("value", b.value).value("bound", b.limit).value("time_s", b.time_s).endObject();
    json.endArray();
    json.beginArray("warnings");
    for (const std::string& warning : result.warnings) json.value("", warning);
    json.endArray();
    json.beginArray("durations_s");
    for (double d : result.plan.trajectory.durations()) json.value("", d);
    json.endArray().endObject();
    out << json.text() << "\n";
    return written ? 0 : 1;
  }
  char line[320];
  std::snprintf(line, sizeof line, "%s: %d pieces, %.3f s, %zu samples -> %s\n", spec.name.c_str(),
                result.plan.trajectory.pieces(), result.plan.trajectory.duration(), result.reference.samples.size(),
                written ? output.c_str() : "(not written)");
  out << line;
  std::snprintf(line, sizeof line, "optimiser: %s%s%s%s after %d iterations, %d evaluations, %.1f ms; jerk energy %.4g\n",
                minco::planStatusName(info.status), info.solver_message.empty() ? "" : " (", info.solver_message.c_str(),
                info.solver_message.empty() ? "" : ")", info.iterations, info.evaluations, 1e3 * info.solve_time_s, info.energy);
  out << line;
  if (info.stretch_rounds > 0) {
    std::snprintf(line, sizeof line, "stretched by %.7g in %d rounds to meet the limits exactly\n", info.stretch_factor,
                  info.stretch_rounds);
    out << line;
  }
  for (const minco::BindingLimit& b : info.binding) {
    std::snprintf(line, sizeof line, "binding: limits.%s %.4g at t = %.2f s (limit %.4g)\n", b.field.c_str(), b.value, b.time_s,
                  b.limit);
    out << line;
  }
  std::snprintf(line, sizeof line,
                "max speed %.3f m/s at %.2f s, max accel %.3f m/s^2 at %.2f s, thrust %.2f..%.2f m/s^2, "
                "rates xy %.3f z %.3f rad/s\n",
                e.speed_mps.value, e.speed_mps.time_s, e.accel_mps2.value, e.accel_mps2.time_s, e.thrust_min_mps2.value,
                e.thrust_max_mps2.value, check.max_rate_xy_radps.value, check.max_rate_z_radps.value);
  out << line;
  return written ? 0 : 1;
}

}  // namespace coni::cli
