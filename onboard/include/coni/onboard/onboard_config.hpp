#pragma once
// The controller config as the YAML of --controller-config has it: the MPC's keys
// (mpc::ControllerConfig) at the top level, as they always were, plus the features beyond
// the paper that sit around the MPC: `estimator:` (the relative-state estimator in the loop)
// and `beta:` (the frame's angular acceleration from the target gyro). The flatness
// feed-forward (`feedforward`) and the soft |v_z| bound (`vz_bound:`) are the MPC's own keys.
// Presets (`--controller NAME`): `default` (the features docs/controller.md measures, on) and
// `baseline` (the paper's formulation), each a YAML over the built-in defaults.
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/mpc/ocp.hpp"

namespace coni::onboard {

struct EstimatorSection {
  bool enabled = true;       // the MPC runs on the estimator's output; false: on the newest measurement and the filtered IMU (the paper)
  bool known_delays = true;  // the closed loop: inputs fused at their stamps, forward_delay_s = the mean command delay
  bool turn_world_bias = true;  // the MPC turns the estimator's W-fixed bias with W over its horizon (false: f held, as in the paper)
  estimation::EstimatorConfig filter = defaultFilter();  // its keys sit beside the two above
  void visit(ConfigVisitor& v);
  void validate() const;
  static estimation::EstimatorConfig defaultFilter();
};

struct BetaSection {
  std::string source = "frame-filter";  // frame-filter (beta from the target gyro, estimator.frame) or imu (as the IMU stream gives it: zero, the paper)
  void visit(ConfigVisitor& v);
  void validate() const;
  bool fromFrameFilter() const { return source == "frame-filter"; }
};

// The vehicle's rotor drag as the controller models it (docs/onboard.md): the estimator's
// prediction and the MPC's horizon both get v_dot -= D (v + Omega x p), D = R diag(k) R^T at
// the attitude of the state they start from.
struct DragSection {
  // kx, ky, kz (1/s, mass-normalised); 0: not modelled (the paper). The default: rotor drag
  // identified on a quadrotor of this class (Faessler, Franchi and Scaramuzza, RA-L 2018).
  Eigen::Vector3d rotor_drag_B_per_s{0.544, 0.386, 0.0};
  void visit(ConfigVisitor& v);
  void validate() const;
};

struct OnboardConfig {
  mpc::ControllerConfig mpc = defaultMpc();  // visited at the top level
  EstimatorSection estimator;
  BetaSection beta;
  DragSection drag;
  void visit(ConfigVisitor& v);
  void validate() const;
  static mpc::ControllerConfig defaultMpc();
  // The paper's formulation around a given MPC config: no estimator, beta as the IMU stream
  // gives it; the MPC's own keys (feed-forward, the |v_z| bound) as given.
  static OnboardConfig paperLoop(const mpc::ControllerConfig& mpc);
};

inline constexpr const char* kDefaultControllerPreset = "default";
const std::vector<std::string>& controllerPresetNames();  // default, baseline
// The preset's YAML; throws InputError naming the known presets for an unknown one.
const std::string& controllerPresetYaml(const std::string& name);

// The preset (empty: "default"), then the YAML file at `path` (empty: none), then the
// overrides (keys as in the YAML: `estimator.enabled`, `weights.position`), each over the last.
OnboardConfig loadOnboardConfig(const std::string& preset, const std::string& path, const std::vector<ConfigOverride>& overrides);
OnboardConfig controllerPreset(const std::string& name);

}  // namespace coni::onboard
