#include "coni/sim/relative_estimate.hpp"

#include "coni/common/rotation.hpp"

namespace coni::sim {

mpc::RelativeState relativeStateFromWorld(const TargetState& target, const QuadrotorState& quadrotor) {
  const Eigen::Quaterniond q_NW = target.q_WN.conjugate();
  mpc::RelativeState relative;
  relative.p_N_m = q_NW * (quadrotor.position_W_m - target.position_W_m);
  relative.v_N_mps = -target.rate_N_radps.cross(relative.p_N_m) +
                     q_NW * (quadrotor.velocity_W_mps - target.velocity_W_mps);
  relative.q_NB = (q_NW * quadrotor.q_WB).normalized();
  return relative;
}

QuadrotorState worldStateFromRelative(const TargetState& target, const mpc::RelativeState& relative) {
  QuadrotorState quadrotor;
  quadrotor.position_W_m = target.position_W_m + target.q_WN * relative.p_N_m;
  quadrotor.velocity_W_mps =
      target.velocity_W_mps + target.q_WN * (relative.v_N_mps + target.rate_N_radps.cross(relative.p_N_m));
  quadrotor.q_WB = (target.q_WN * relative.q_NB).normalized();
  // A body that keeps its attitude in N turns with N: w_B = R_BN Omega.
  quadrotor.rate_B_radps = relative.q_NB.conjugate() * target.rate_N_radps;
  quadrotor.thrust_mps2 = kGravity_mps2;
  return quadrotor;
}

void EstimateNoiseConfig::visit(ConfigVisitor& v) {
  v.field("position_m", position_m, "1 sigma per axis on p");
  v.field("velocity_mps", velocity_mps, "1 sigma per axis on v");
  v.field("attitude_rad", attitude_rad, "1 sigma per axis of the attitude error's rotation vector");
  v.field("latency_s", latency_s, "the estimate describes the truth this long ago");
}

void EstimateNoiseConfig::validate() const {
  requireField(position_m >= 0.0, "estimate.position_m", ">= 0", position_m);
  requireField(velocity_mps >= 0.0, "estimate.velocity_mps", ">= 0", velocity_mps);
  requireField(attitude_rad >= 0.0, "estimate.attitude_rad", ">= 0", attitude_rad);
  requireField(latency_s >= 0.0 && latency_s <= 1.0, "estimate.latency_s", "in [0, 1]", latency_s);
}

RelativeEstimator::RelativeEstimator(const EstimateNoiseConfig& config, std::uint64_t seed)
    : config_(config),
      position_noise_(deriveSeed(seed, 301)),
      velocity_noise_(deriveSeed(seed, 302)),
      attitude_noise_(deriveSeed(seed, 303)) {
  config_.validate();
}

mpc::RelativeState RelativeEstimator::estimate(double t_s, const mpc::RelativeState& truth) {
  history_.emplace_back(t_s, truth);
  // Keep the newest sample that is old enough, and everything after it. A tiny slack
  // keeps a latency that is a whole number of steps from losing a step to round-off.
  const double cutoff = t_s - config_.latency_s + 1e-9;
  while (history_.size() > 1 && history_[1].first <= cutoff) history_.pop_front();
  mpc::RelativeState estimate = history_.front().second;
  estimate.p_N_m += position_noise_.gaussian3(config_.position_m);
  estimate.v_N_mps += velocity_noise_.gaussian3(config_.velocity_mps);
  estimate.q_NB = (estimate.q_NB * quaternionFromRotationVector(attitude_noise_.gaussian3(config_.attitude_rad))).normalized();
  return estimate;
}

}  // namespace coni::sim
