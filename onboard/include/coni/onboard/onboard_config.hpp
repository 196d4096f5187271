#pragma once
// The controller config as the YAML of --controller-config has it: the MPC's keys
// (mpc::ControllerConfig) at the top level, as they always were, plus the features beyond
// the paper that sit around the MPC: `estimator:` (the relative-state estimator in the loop)
// and `beta:` (the frame's angular acceleration from the target gyro). The flatness
// feed-forward (`feedforward`) and the soft |v_z| bound (`vz_bound:`) are the MPC's own keys.
// and `model:` (what it models of the vehicle; the MPC's input bounds are the vehicle's limits).
// Presets (`--controller NAME`): `default` (the features docs/controller.md measures, on: the
// built-in defaults, OnboardConfig{}; its YAML sets nothing) and `baseline` (the paper's
// formulation, OnboardConfig::paperLoop(); its YAML is the only definition), each a YAML over
// the built-in defaults.
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace coni::onboard {

struct EstimatorSection {
  bool enabled = true;       // the MPC runs on the estimator's output; false: on the newest measurement and the filtered IMU (the paper)
  bool known_delays = true;  // the closed loop: inputs fused at their stamps, forward_delay_s = the mean command delay
  bool turn_world_bias = true;  // the MPC turns the estimator's W-fixed bias with W over its horizon (false: f held, as in the paper)
  double forward_delay_s = 0.0;  // with known_delays false: how far past the time asked the output is predicted
  estimation::EstimatorConfig filter;  // its keys sit beside the ones above; its defaults are the estimator's own
  void visit(ConfigVisitor& v);
  void validate() const;
  // How far the estimator predicts: with known_delays the mean command delay the vehicle knows,
  // else forward_delay_s.
  double forwardDelay_s(double command_delay_s) const;
};

struct BetaSection {
  std::string source = "frame-filter";  // frame-filter (beta from the target gyro, estimator.frame) or imu (as the IMU stream gives it: zero, the paper)
  double hold_s = 0.2;  // how far into the horizon Omega follows beta, then held (>= horizon_s: the whole horizon, the paper)
  void visit(ConfigVisitor& v);
  void validate() const;
  bool fromFrameFilter() const { return source == "frame-filter"; }
};

// What the controller models of the vehicle (docs/onboard.md): by default the vehicle it flies,
// its limits as the MPC's input bounds and its rotor drag in the estimator's prediction and
// the MPC's horizon (v_dot -= D (v + Omega x p), D = R diag(k) R^T at the start attitude).
struct ModelSection {
  // "flown": the vehicle being flown; else a shipped vehicle or a vehicle YAML to model
  // instead, a deliberate model error that every report names.
  std::string vehicle = "flown";
  bool rotor_drag = true;  // the modelled vehicle's rotor drag in the model (false: none, as in the paper)
  void visit(ConfigVisitor& v);
  void validate() const;
  bool modelsFlownVehicle() const { return vehicle == "flown"; }
};

struct OnboardConfig {
  mpc::ControllerConfig mpc;  // visited at the top level
  EstimatorSection estimator;
  BetaSection beta;
  ModelSection model;
  void visit(ConfigVisitor& v);
  void validate() const;
  // The paper's formulation, the `baseline` preset (presets/baseline.yaml): no estimator, beta
  // as the IMU stream gives it (zero), hover as the input reference, no |v_z| bound, no drag.
  static OnboardConfig paperLoop();
};

inline constexpr const char* kDefaultControllerPreset = "default";
const std::vector<std::string>& controllerPresetNames();  // default, baseline
// The preset's YAML; throws InputError naming the known presets for an unknown one.
const std::string& controllerPresetYaml(const std::string& name);

// The preset (empty: "default"), then the YAML file at `path` (empty: none), then the
// overrides (keys as in the YAML: `estimator.enabled`, `weights.position`), each over the last.
OnboardConfig loadOnboardConfig(const std::string& preset, const std::string& path, const std::vector<ConfigOverride>& overrides);
OnboardConfig controllerPreset(const std::string& name);

// The vehicle the controller models: `flown`, or the one model.vehicle names (loaded; an
// InputError names it when it cannot be).
vehicles::VehicleDescription modelledVehicle(const OnboardConfig& config, const vehicles::VehicleDescription& flown);
// The MPC's config as the controller flies it: the modelled vehicle's limits as the input
// bounds, and beta.hold_s as the horizon's beta hold (neither is an MPC key of its own).
mpc::ControllerConfig mpcOnVehicle(const OnboardConfig& config, const vehicles::VehicleDescription& modelled);
// The rotor drag the controller models (zero with model.rotor_drag false).
Eigen::Vector3d modelledRotorDrag_B_per_s(const OnboardConfig& config, const vehicles::VehicleDescription& modelled);

}  // namespace coni::onboard
