#pragma once
// The controller as it runs on the vehicle at each control step (docs/controller.md):
// stamped relative measurements and raw target-IMU samples go to the relative-state
// estimator as they arrive; the step asks it for the state at the time the command will
// apply, with its bias-corrected f and its Omega and beta, fills the reference window at that
// time and runs the MPC; the command goes back to the estimator with its apply time. With
// the estimator off (or before it has a measurement) the MPC runs on the newest measurement
// and the filtered IMU, as in the paper. Everything is sized at construction: the calls
// below allocate nothing, never throw and never return a non-finite command.
#include <optional>
#include <vector>

#include "coni/estimation/frame_filter.hpp"
#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"

namespace coni::onboard {

struct OnboardStepInfo {
  mpc::SolveInfo solve;
  double state_time_s = 0.0;    // the time the MPC's x0 describes: t, or t + the forward delay on the estimator
  mpc::RelativeState x0;        // what the MPC ran on
  mpc::FrameMotion frame;       // the frame motion it held over the horizon
  bool from_estimator = false;  // false: the newest measurement (estimator off or not yet valid)
  estimation::EstimatorStatus estimator_status = estimation::EstimatorStatus::kUninitialised;
  Eigen::Vector3d specific_force_bias_N_mps2 = Eigen::Vector3d::Zero();  // the estimator's (zero off it)
  Eigen::Vector3d world_bias_N_mps2 = Eigen::Vector3d::Zero();           // its part fixed in W (zero off it)
};

class OnboardController {
 public:
  // `modelled`: the vehicle the controller models (modelledVehicle(config, flown)): its limits
  // bound the MPC's inputs, its rotor drag enters the model unless model.rotor_drag is false.
  // `command_delay_s`: the known mean delay from the step to when its command applies (with
  // estimator.known_delays the estimator's forward delay, else estimator.forward_delay_s). The
  // estimator gets both as inputs beside its config. Throws InputError for an invalid config
  // or vehicle.
  OnboardController(const OnboardConfig& config, const vehicles::VehicleDescription& modelled, double command_delay_s);
  const OnboardConfig& config() const { return config_; }
  const vehicles::VehicleDescription& modelledVehicle() const { return modelled_; }
  int horizon() const { return controller_.horizon(); }
  bool usesImuSamples() const { return config_.estimator.enabled || config_.beta.fromFrameFilter(); }
  double forwardDelay_s() const { return forward_delay_s_; }

  // A raw target-IMU sample (f, Omega; beta ignored): the time it describes and its arrival.
  void addImu(double stamp_s, double arrival_s, const mpc::FrameMotion& raw) noexcept;
  // A relative measurement (p, v, q_NB): the time it describes and its arrival.
  void addMeasurement(double stamp_s, double arrival_s, const mpc::RelativeState& measured) noexcept;

  // The control step at time t_s. `newest_measurement` and `filtered_imu` are the paper's
  // inputs, used when the estimator is off or not yet valid.
  mpc::Command step(double t_s, const mpc::RelativeState& newest_measurement, const mpc::FrameMotion& filtered_imu,
                    const mpc::ReferenceWindow& window, OnboardStepInfo& info) noexcept;

  // The reference window of the last step (at info.state_time_s + k step_s).
  const std::vector<mpc::StageReference>& references() const { return references_; }
  // Null with the estimator off.
  const estimation::EstimatorCounts* estimatorCounts() const { return estimator_ ? &estimator_->counts() : nullptr; }
  const mpc::Controller& mpcController() const { return controller_; }

 private:
  OnboardConfig config_;
  vehicles::VehicleDescription modelled_;
  Eigen::Vector3d rotor_drag_B_per_s_;  // what the model carries of the vehicle's rotor drag
  double forward_delay_s_ = 0.0;
  mpc::Controller controller_;
  std::vector<mpc::StageReference> references_;
  std::optional<estimation::RelativeStateEstimator> estimator_;  // built at construction when enabled
  estimation::FrameMotionFilter frame_filter_;  // beta on the paper's path
};

}  // namespace coni::onboard
