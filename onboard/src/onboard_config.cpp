#include "coni/onboard/onboard_config.hpp"

#include <algorithm>
#include <map>

#include "preset_texts.hpp"  // generated from onboard/presets/*.yaml by CMake

namespace coni::onboard {

estimation::EstimatorConfig EstimatorSection::defaultFilter() {
  estimation::EstimatorConfig filter;
  // The estimator library's defaults, but tuned for flight (docs/controller.md has the
  // measurements). The bias starts wide: in flight it holds the thrust-scale error too (8 %
  // of hover, 0.8 m/s^2, in the realistic profile), which the library's 0.3 m/s^2 would take
  // seconds to reach. It walks fast: drag in a wind constant in W turns in N at the target's
  // yaw rate (0.9 m/s^2 turning at 0.71 rad/s), which 0.05 m/s^3/sqrt(Hz) follows late
  // (e_true 0.14 against 0.034 m with 1.0, drag and wind alone). Faster is not better: gusts
  // would want 3 (the realistic Table I's row 9: e_true 0.116 m with 1, 0.108 with 3), but
  // behind 0.3 s of estimate latency the bias is barely observable and the flight's e_true
  // grows from 0.054 m with 1 to 0.117 with 1.5 and 0.49 with 3. The rate noise is wide: the
  // rate loop does not follow w exactly (its gyro bias, a centre-of-gravity torque it winds
  // up against), and at 0.03 the gate rejects good measurements and the filter resets.
  filter.initial_bias_sigma_mps2 = 1.0;
  filter.bias_walk_mps3_rthz = 1.0;
  filter.rate_noise_radps_rthz = 0.3;
  // Drag in a steady wind is fixed in W: a second bias turning in N follows it where the walk
  // in N cannot (the realistic Table I's rows 9-12: e_true 7 to 9 % lower with it and
  // turn_world_bias; docs/onboard.md).
  filter.estimate_world_bias = true;
  return filter;
}

void EstimatorSection::visit(ConfigVisitor& v) {
  v.field("enabled", enabled,
          "the MPC runs on the relative-state estimator's output, predicted to when the command applies (false: on the "
          "newest measurement and the filtered IMU, as in the paper)");
  v.field("known_delays", known_delays,
          "fly: measurements and IMU samples fused at their stamps and forward_delay_s set to the mean command delay (false: "
          "the latencies and forward_delay_s below)");
  v.field("turn_world_bias", turn_world_bias,
          "the MPC turns the estimator's W-fixed bias (estimate_world_bias) with W over its horizon, as drag in a steady "
          "wind turns in N (false: f held over the horizon, as in the paper)");
  v.field("forward_delay_s", forward_delay_s,
          "with known_delays false: the output is predicted this far past the time asked, until the next command applies",
          Range::closed(0.0, 0.5));
  filter.visit(v);  // the estimator's own keys (docs/estimator.md) beside these
}

void EstimatorSection::validate() const {
  filter.validate();
  requireField(filter.max_extrapolation_s > filter.imu_latency_s + forward_delay_s, "max_extrapolation_s",
               "above imu_latency_s + forward_delay_s", filter.max_extrapolation_s);
}

double EstimatorSection::forwardDelay_s(double command_delay_s) const { return known_delays ? command_delay_s : forward_delay_s; }

void BetaSection::visit(ConfigVisitor& v) {
  v.field("source", source,
          "beta held over the horizon: frame-filter (from the target gyro by the frame filter estimator.frame) or imu (as the "
          "IMU stream gives it: zero, as in the paper)");
  v.field("hold_s", hold_s,
          "how far into the horizon the frame's rate follows beta, Omega(t) = Omega + beta min(t, hold_s), then held: an "
          "angular acceleration rarely lasts the whole horizon (at least horizon_s: over the whole horizon, as in the paper)",
          Range::closed(0.0, 1e3));
}

void BetaSection::validate() const {
  if (source != "frame-filter" && source != "imu")
    throw InputError("source: unknown source '" + source + "' (known: frame-filter, imu)");
}

void ModelSection::visit(ConfigVisitor& v) {
  v.field("vehicle", vehicle,
          "the vehicle the controller models: flown (the one being flown), or a shipped vehicle (paper, realistic) or a vehicle "
          "YAML to model instead, a deliberate model error that every report names");
  v.field("rotor_drag", rotor_drag,
          "the modelled vehicle's rotor drag in the estimator's prediction and the MPC's horizon, a = -R diag(k) R^T (v + Omega "
          "x p) (false: none, as in the paper)");
}

void ModelSection::validate() const {
  if (vehicle.empty()) throw InputError("vehicle: empty (flown, a shipped vehicle or a vehicle YAML)");
  if (modelsFlownVehicle() || vehicles::namesVehicleFile(vehicle)) return;
  const auto& names = vehicles::shippedVehicleNames();
  if (std::find(names.begin(), names.end(), vehicle) == names.end())
    throw InputError("vehicle: unknown vehicle '" + vehicle + "' (flown, paper, realistic, or the path of a vehicle YAML)");
}

vehicles::VehicleDescription modelledVehicle(const OnboardConfig& config, const vehicles::VehicleDescription& flown) {
  if (config.model.modelsFlownVehicle()) return flown;
  try {
    return vehicles::loadVehicle(config.model.vehicle);
  } catch (const InputError& error) {
    throw InputError(std::string("model.vehicle: ") + error.what());
  }
}

mpc::ControllerConfig mpcOnVehicle(const OnboardConfig& config, const vehicles::VehicleDescription& modelled) {
  mpc::ControllerConfig mpc = config.mpc;
  mpc.thrust_min_mps2 = modelled.limits.thrust_min_mps2;
  mpc.thrust_max_mps2 = modelled.limits.thrust_max_mps2;
  mpc.rate_max_xy_radps = modelled.limits.rate_max_xy_radps;
  mpc.rate_max_z_radps = modelled.limits.rate_max_z_radps;
  mpc.beta_hold_s = config.beta.hold_s;
  return mpc;
}

Eigen::Vector3d modelledRotorDrag_B_per_s(const OnboardConfig& config, const vehicles::VehicleDescription& modelled) {
  return config.model.rotor_drag ? modelled.drag.rotor_drag_B_per_s : Eigen::Vector3d::Zero();
}

OnboardConfig OnboardConfig::paperLoop() {
  static const OnboardConfig baseline = controllerPreset("baseline");  // presets/baseline.yaml defines it
  return baseline;
}

void OnboardConfig::visit(ConfigVisitor& v) {
  mpc.visit(v);  // the MPC's keys at the top level, as before the composition
  v.section("estimator", estimator, "the relative-state estimator in the loop (docs/estimator.md)");
  v.section("beta", beta, "the frame's angular acceleration over the horizon");
  v.section("model", model, "what the controller models of the vehicle (its limits bound the MPC's inputs)");
}

void OnboardConfig::validate() const {
  mpc.validate();  // visited at the top level, so not a section validateConfig() runs
}

const std::vector<std::string>& controllerPresetNames() {
  static const std::vector<std::string> names = {"default", "baseline"};
  return names;
}

const std::string& controllerPresetYaml(const std::string& name) {
  static const std::map<std::string, std::string> texts = {{"default", kPresetDefault}, {"baseline", kPresetBaseline}};
  const auto it = texts.find(name);
  if (it == texts.end()) throw InputError("--controller: unknown controller preset '" + name + "' (known: default, baseline)");
  return it->second;
}

OnboardConfig loadOnboardConfig(const std::string& preset, const std::string& path, const std::vector<ConfigOverride>& overrides) {
  const std::string name = preset.empty() ? kDefaultControllerPreset : preset;
  return loadOverPreset<OnboardConfig>(controllerPresetYaml(name), "controller preset '" + name + "'", path, overrides);
}

OnboardConfig controllerPreset(const std::string& name) { return loadOnboardConfig(name, "", {}); }

}  // namespace coni::onboard
