#include "coni/sim/run_report.hpp"

#include <cmath>

#include "coni/common/config_json.hpp"
#include "coni/sim/target_motion.hpp"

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
  // v and omega only where the motion flies them: null for a still target, omega null for an
  // s-curve, both for the random motion (its own section bounds its speed and yaw rate).
  const MotionConfig& motion = in.simulator.motion;
  json.value("motion", std::string_view(motion.type));
  if (motionReads(motion.type, "speed_mps")) json.value("v_mps", motion.speed_mps);
  else json.null("v_mps");
  if (motionReads(motion.type, "yaw_rate_radps")) json.value("omega_radps", motion.yaw_rate_radps);
  else json.null("omega_radps");
  json.value("seed", in.simulator.seed);
  textOrNull(json, "profile", in.profile);
  textOrNull(json, "controller_preset", in.controller_preset);
  textOrNull(json, "scene", in.scene_path);
  textOrNull(json, "reference_fnv1a64", in.reference_fnv1a64);
  textOrNull(json, "scene_fnv1a64", in.scene_fnv1a64);
  json.value("duration_s", in.duration_s);
  writeConfigJson(json, "simulator", in.simulator);
  writeConfigJson(json, "controller", in.controller);
  // The vehicle flown and the one the controller models, in full: a model error is named.
  writeConfigJson(json, "vehicle", in.simulator.vehicle);
  writeControllerModelJson(json, in.controller, in.simulator.vehicle);
  json.endObject();
}

void writeControllerModelJson(JsonWriter& json, const onboard::OnboardConfig& controller, const vehicles::VehicleDescription& flown) {
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(controller, flown);
  const Eigen::Vector3d drag = onboard::modelledRotorDrag_B_per_s(controller, modelled);
  json.beginObject("controller_model")
      .value("vehicle", std::string_view(modelled.name))
      .value("is_flown_vehicle", controller.model.modelsFlownVehicle());
  json.beginArray("rotor_drag_B_per_s").value("", drag.x()).value("", drag.y()).value("", drag.z()).endArray();
  json.value("thrust_min_mps2", modelled.limits.thrust_min_mps2)
      .value("thrust_max_mps2", modelled.limits.thrust_max_mps2)
      .value("rate_max_xy_radps", modelled.limits.rate_max_xy_radps)
      .value("rate_max_z_radps", modelled.limits.rate_max_z_radps)
      .endObject();
}

namespace {

void numberOrNull(JsonWriter& json, std::string_view key, double value) {
  if (std::isfinite(value)) json.value(key, value);
  else json.null(key);
}

}  // namespace

void writeFlightMetricsJson(JsonWriter& w, const FlightMetrics& m) {
  w.beginObject("outcome")
      .value("status", flightOutcomeName(m.outcome.outcome))
      .value("succeeded", flightSucceeded(m.outcome.outcome))
      .value("time_s", m.outcome.time_s);
  textOrNull(w, "object", m.outcome.object);
  w.value("reason", std::string_view(m.outcome.reason)).endObject();
  w.beginArray("start_N_m").value("", m.start_N_m.x()).value("", m.start_N_m.y()).value("", m.start_N_m.z()).endArray();
  w.value("steps", m.steps).value("estimate_steps", m.estimate_steps);
  numberOrNull(w, "mean_error_m", m.mean_error_m);
  numberOrNull(w, "max_error_m", m.max_error_m);
  w.value("mean_true_error_m", m.mean_true_error_m).value("max_true_error_m", m.max_true_error_m);
  numberOrNull(w, "mean_x0_error_m", m.mean_x0_error_m);
  numberOrNull(w, "max_x0_error_m", m.max_x0_error_m);
  const auto spread = [&](const char* name, const Spread& s) {
    w.beginObject(name).value("median", s.median).value("p99", s.p99).value("max", s.max).endObject();
  };
  // The solve, and its preparation and feedback phases (mpc::SolveInfo).
  w.beginObject("solver_time_us")
      .value("median", m.solver_time_median_us)
      .value("p99", m.solver_time_p99_us)
      .value("max", m.solver_time_max_us);
  spread("preparation", m.solver_preparation_us);
  spread("feedback", m.solver_feedback_us);
  w.endObject();
  // The whole onboard cost of a control period, by part (OnboardCost).
  w.beginObject("onboard_time_us");
  spread("input", m.cost.input_us);
  spread("step", m.cost.step_us);
  spread("period", m.cost.period_us);
  w.endObject();
  w.beginObject("status_counts");
  for (int s = 0; s < mpc::kSolveStatusCount; ++s)
    w.value(mpc::solveStatusName(static_cast<mpc::SolveStatus>(s)), m.status_counts[s]);
  w.endObject().value("fallbacks", m.fallbacks).value("mean_command_delay_s", m.mean_command_delay_s);
  if (m.ends_on_pad || m.touchdown.reached)
    w.beginObject("touchdown")
        .value("reached", m.touchdown.reached)
        .value("on_pad", m.touchdown.on_pad)
        .value("time_s", m.touchdown.time_s)
        .value("position_error_m", m.touchdown.position_error_m)
        .value("relative_speed_mps", m.touchdown.relative_speed_mps)
        .endObject();
  else
    w.null("touchdown");
  const FaultRecovery& f = m.faults;
  if (f.any) {
    w.beginObject("faults")
        .value("first_start_s", f.first_start_s)
        .value("last_end_s", f.last_end_s)
        .value("fault_steps", f.fault_steps);
    numberOrNull(w, "nominal_true_error_m", f.nominal_true_error_m);
    numberOrNull(w, "recovery_s", f.recovery_s);
    w.value("worst_true_error_m", f.worst_true_error_m)
        .value("commands_finite", f.commands_finite)
        .value("max_command_bound_excess", f.max_command_deviation)
        .endObject();
  } else {
    w.null("faults");
  }
  const EstimatorMetrics& e = m.estimator;
  if (e.enabled) {
    const estimation::EstimatorCounts& c = e.counts;
    const Eigen::Vector3d& b = e.specific_force_bias_N_mps2;
    w.beginObject("estimator")
        .value("estimator_steps", e.estimator_steps)
        .value("forward_delay_s", e.forward_delay_s)
        .value("imu_samples", static_cast<std::int64_t>(c.imu_samples))
        .value("measurements_accepted", static_cast<std::int64_t>(c.measurements_accepted))
        .value("measurements_rejected", static_cast<std::int64_t>(c.measurements_rejected))
        .value("outliers_arrived", e.outliers_arrived)
        .value("measurements_too_old", static_cast<std::int64_t>(c.measurements_too_old))
        .value("invalid_inputs", static_cast<std::int64_t>(c.invalid_inputs))
        .value("resets", static_cast<std::int64_t>(c.resets))
        .value("last_reset", estimation::resetReasonName(c.last_reset));
    w.beginArray("specific_force_bias_N_mps2").value("", b.x()).value("", b.y()).value("", b.z()).endArray();
    w.endObject();
  } else {
    w.null("estimator");
  }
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
