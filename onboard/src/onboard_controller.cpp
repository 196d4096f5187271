#include "coni/onboard/onboard_controller.hpp"

#include <cmath>

namespace coni::onboard {
namespace {

const OnboardConfig& validated(const OnboardConfig& config) {
  validateConfig(config);
  return config;
}

const vehicles::VehicleDescription& validated(const vehicles::VehicleDescription& vehicle) {
  try {
    validateConfig(vehicle);
  } catch (const InputError& error) {
    throw InputError("modelled vehicle '" + vehicle.name + "': " + error.what());
  }
  return vehicle;
}

}  // namespace

OnboardController::OnboardController(const OnboardConfig& config, const vehicles::VehicleDescription& modelled,
                                     double command_delay_s)
    : config_(validated(config)),
      modelled_(validated(modelled)),
      rotor_drag_B_per_s_(modelledRotorDrag_B_per_s(config, modelled)),
      controller_(mpcOnVehicle(config, modelled)),
      references_(controller_.horizon() + 1),
      frame_filter_(config.estimator.filter.frame) {
  requireField(std::isfinite(command_delay_s) && command_delay_s >= 0.0 && command_delay_s <= 0.5, "command delay",
               "in [0, 0.5] s", command_delay_s);
  forward_delay_s_ = config_.estimator.forwardDelay_s(command_delay_s);
  if (config_.estimator.enabled) {
    // The filter's tuning as configured; how far it predicts and the drag it models are the
    // loop's and the modelled vehicle's.
    try {
      estimator_.emplace(config_.estimator.filter, forward_delay_s_, rotor_drag_B_per_s_);
    } catch (const InputError& error) {
      throw InputError(std::string("estimator.") + error.what());
    }
  }
}

void OnboardController::addImu(double stamp_s, double arrival_s, const mpc::FrameMotion& raw) noexcept {
  const double t = config_.estimator.known_delays ? stamp_s : arrival_s - config_.estimator.filter.imu_latency_s;
  if (estimator_) {
    if (config_.estimator.known_delays) estimator_->addImu(stamp_s, raw);
    else estimator_->addImuReceived(arrival_s, raw);
  }
  // The paper's path takes beta from a frame filter of its own (the estimator's is inside it).
  if (config_.beta.fromFrameFilter() && std::isfinite(t) && raw.specific_force_N_mps2.allFinite() && raw.rate_N_radps.allFinite())
    frame_filter_.add(t, raw);
}

void OnboardController::addMeasurement(double stamp_s, double arrival_s, const mpc::RelativeState& measured) noexcept {
  if (!estimator_) return;
  if (config_.estimator.known_delays) estimator_->addMeasurement(stamp_s, measured, true);
  else estimator_->addMeasurementReceived(arrival_s, measured, true);
}

mpc::Command OnboardController::step(double t_s, const mpc::RelativeState& newest_measurement,
                                     const mpc::FrameMotion& filtered_imu, const mpc::ReferenceWindow& window,
                                     OnboardStepInfo& info) noexcept {
  info = OnboardStepInfo{};
  info.state_time_s = t_s;
  info.x0 = newest_measurement;
  info.frame = filtered_imu;
  if (estimator_) {
    const estimation::EstimatorOutput out = estimator_->estimate(t_s);
    info.estimator_status = out.status;
    if (out.valid()) {
      info.from_estimator = true;
      info.state_time_s = out.t_s;
      info.x0 = out.state;
      info.frame = out.frame;  // f less the bias, Omega and beta from the estimator's frame filter
      info.specific_force_bias_N_mps2 = out.specific_force_bias_N_mps2;
      info.world_bias_N_mps2 = out.world_bias_N_mps2;
    }
  }
  if (!config_.beta.fromFrameFilter()) {
    info.frame.angular_accel_N_radps2 = filtered_imu.angular_accel_N_radps2;
  } else if (!info.from_estimator && frame_filter_.ready()) {
    info.frame.angular_accel_N_radps2 = frame_filter_.at(t_s).angular_accel_N_radps2;
  }
  // The drag held over the horizon at the attitude the plan starts from.
  if (rotor_drag_B_per_s_.any()) info.frame.drag_N_per_s = mpc::rotorDragInN(info.x0.q_NB, rotor_drag_B_per_s_);
  mpc::Command command;
  try {
    window.fill(info.state_time_s, config_.mpc.step_s, config_.mpc.feedforward, references_);
    const Eigen::Vector3d world_fixed =
        info.from_estimator && config_.estimator.turn_world_bias ? info.world_bias_N_mps2 : Eigen::Vector3d::Zero().eval();
    command = controller_.step(info.state_time_s, info.x0, info.frame, references_, info.solve, world_fixed);
  } catch (...) {  // a window that throws: hover, said so (the MPC's own step never throws)
    command = mpc::Command{};
    info.solve.status = mpc::SolveStatus::kSolverFailed;
    info.solve.fallback = true;
  }
  if (estimator_) estimator_->addCommand(t_s + forward_delay_s_, command);
  return command;
}

}  // namespace coni::onboard
