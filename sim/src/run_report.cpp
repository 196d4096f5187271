#include "coni/sim/run_report.hpp"

#include <cmath>

#include "coni/common/config_json.hpp"

namespace coni::sim {
namespace {

void textOrNull(JsonWriter& json, std::string_view key, const std::string& text) {
  if (text.empty()) json.null(key);
  else json.value(key, std::string_view(text));
}

}  // namespace

void writeRunInputsJson(JsonWriter& json, const RunInputs& in) {
  json.beginObject("inputs");
  json.value("scheme", std::string_view(in.scheme));
  textOrNull(json, "reference", in.reference_path);
  textOrNull(json, "reference_name", in.reference_name);
  if (in.point_N_m.allFinite())
    json.beginArray("point_N_m").value("", in.point_N_m.x()).value("", in.point_N_m.y()).value("", in.point_N_m.z()).endArray();
  else
    json.null("point_N_m");
  json.value("motion", std::string_view(in.simulator.motion.type))
      .value("v_mps", in.simulator.motion.speed_mps)
      .value("omega_radps", in.simulator.motion.yaw_rate_radps)
      .value("seed", in.simulator.seed);
  textOrNull(json, "profile", in.profile);
  textOrNull(json, "scene", in.scene_path);
  json.value("duration_s", in.duration_s);
  writeConfigJson(json, "simulator", in.simulator);
  writeConfigJson(json, "controller", in.controller);
  json.endObject();
}

void writeFlightMetricsJson(JsonWriter& w, const FlightMetrics& m) {
  w.value("steps", m.steps)
      .value("mean_error_m", m.mean_error_m)
      .value("max_error_m", m.max_error_m)
      .value("mean_true_error_m", m.mean_true_error_m)
      .value("max_true_error_m", m.max_true_error_m);
  w.beginObject("solver_time_us")
      .value("median", m.solver_time_median_us)
      .value("p99", m.solver_time_p99_us)
      .value("max", m.solver_time_max_us)
      .endObject();
  w.beginObject("status_counts");
  for (int s = 0; s < mpc::kSolveStatusCount; ++s)
    w.value(mpc::solveStatusName(static_cast<mpc::SolveStatus>(s)), m.status_counts[s]);
  w.endObject().value("fallbacks", m.fallbacks);
  if (m.ends_on_pad)
    w.beginObject("touchdown")
        .value("reached", m.touchdown.reached)
        .value("time_s", m.touchdown.time_s)
        .value("position_error_m", m.touchdown.position_error_m)
        .value("relative_speed_mps", m.touchdown.relative_speed_mps)
        .endObject();
  else
    w.null("touchdown");
}

std::string runJson(const RunInputs& inputs, const FlightMetrics& metrics) {
  JsonWriter json;
  json.beginObject();
  writeRunInputsJson(json, inputs);
  writeFlightMetricsJson(json, metrics);
  json.endObject();
  return json.text();
}

}  // namespace coni::sim
