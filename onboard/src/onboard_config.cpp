#include "coni/onboard/onboard_config.hpp"

#include <algorithm>
#include <map>

#include "preset_texts.hpp"  // generated from onboard/presets/*.yaml by CMake

namespace coni::onboard {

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
