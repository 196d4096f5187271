#include "coni/sim/relative_estimate.hpp"

#include <cmath>
#include <limits>

#include "coni/common/rotation.hpp"
#include "coni/sim/faults.hpp"
#include "coni/sim/seed_streams.hpp"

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

void CorrelatedNoiseConfig::visit(ConfigVisitor& v) {
  v.field("position_m", position_m, "stationary 1 sigma per axis of a Gauss-Markov error on p; 0 = off",
          Range::closed(0.0, 10.0));
  v.field("velocity_mps", velocity_mps, "the same on v", Range::closed(0.0, 10.0));
  v.field("time_constant_s", time_constant_s, "its correlation time: autocorrelation exp(-lag / this)",
          Range::closed(0.001, 1000.0));
}

void LocalisationConfig::visit(ConfigVisitor& v) {
  v.field("position_m", position_m, "white noise, 1 sigma per axis on p", Range::closed(0.0, 10.0));
  v.field("velocity_mps", velocity_mps, "white noise, 1 sigma per axis on v", Range::closed(0.0, 10.0));
  v.field("attitude_rad", attitude_rad, "1 sigma per axis of the attitude error's rotation vector", Range::closed(0.0, 1.0));
  v.field("latency_s", latency_s, "a measurement describes the truth this long ago", Range::closed(0.0, 1.0));
  v.field("rate_hz", rate_hz, "0: a fresh measurement at every control step (the paper's); else measurements at this rate",
          Range::closed(1.0, 1000.0).orZero());
  v.section("correlated", correlated, "noise correlated in time (Gauss-Markov)");
  v.field("outlier_probability", outlier_probability, "per measurement, the chance it is an outlier",
          Range::closed(0.0, 1.0));
  v.field("outlier_m", outlier_m, "an outlier's position error, in a random direction", Range::closed(0.0, 100.0));
  v.field("dropout_probability", dropout_probability, "per measurement, the chance it never arrives",
          Range::openHigh(0.0, 1.0));
}

SimulatedLocalisation::SimulatedLocalisation(const LocalisationConfig& config, std::uint64_t seed)
    : config_(config),
      position_noise_(deriveSeed(seed, seed_streams::kEstimatePositionNoise)),
      velocity_noise_(deriveSeed(seed, seed_streams::kEstimateVelocityNoise)),
      attitude_noise_(deriveSeed(seed, seed_streams::kEstimateAttitudeNoise)),
      correlated_noise_(deriveSeed(seed, seed_streams::kEstimateCorrelatedNoise)),
      outlier_draws_(deriveSeed(seed, seed_streams::kEstimateOutliers)),
      dropout_draws_(deriveSeed(seed, seed_streams::kEstimateDropouts)),
      fault_draws_(deriveSeed(seed, seed_streams::kEstimateFaultOutliers)) {
  validateConfig(config_);
}

mpc::RelativeState SimulatedLocalisation::estimate(double t_s, const mpc::RelativeState& truth, double extra_latency_s) {
  history_.emplace_back(t_s, truth);
  // Keep the newest sample that is old enough, and everything after it. A tiny slack
  // keeps a latency that is a whole number of steps from losing a step to round-off.
  const double cutoff = t_s - config_.latency_s - extra_latency_s + 1e-9;
  while (history_.size() > 1 && history_[1].first <= cutoff) history_.pop_front();
  mpc::RelativeState estimate = history_.front().second;
  estimate.p_N_m += position_noise_.gaussian3(config_.position_m);
  estimate.v_N_mps += velocity_noise_.gaussian3(config_.velocity_mps);
  estimate.q_NB = (estimate.q_NB * quaternionFromRotationVector(attitude_noise_.gaussian3(config_.attitude_rad))).normalized();
  return estimate;
}

bool SimulatedLocalisation::measure(double t_s, const mpc::RelativeState& truth, unsigned fault_mask, double extra_latency_s,
                                double fault_outlier_m, RelativeMeasurement& out) {
  out.state = estimate(t_s, truth, extra_latency_s);
  out.arrival_s = t_s;
  return finish(history_.front().first, fault_mask, fault_outlier_m, out);
}

bool SimulatedLocalisation::measureNow(double stamp_s, const mpc::RelativeState& truth, unsigned fault_mask, double fault_outlier_m,
                                   RelativeMeasurement& out) {
  out.state = truth;
  out.state.p_N_m += position_noise_.gaussian3(config_.position_m);
  out.state.v_N_mps += velocity_noise_.gaussian3(config_.velocity_mps);
  out.state.q_NB = (out.state.q_NB * quaternionFromRotationVector(attitude_noise_.gaussian3(config_.attitude_rad))).normalized();
  return finish(stamp_s, fault_mask, fault_outlier_m, out);
}

bool SimulatedLocalisation::finish(double stamp_s, unsigned fault_mask, double fault_outlier_m, RelativeMeasurement& out) {
  out.stamp_s = stamp_s;
  // The Gauss-Markov error, exactly discretised over the time since its last draw.
  const CorrelatedNoiseConfig& c = config_.correlated;
  const Eigen::Vector3d wp = correlated_noise_.gaussian3(1.0), wv = correlated_noise_.gaussian3(1.0);
  if (correlated_time_s_ < 0.0) {
    correlated_p_ = c.position_m * wp;
    correlated_v_ = c.velocity_mps * wv;
  } else {
    const double a = std::exp(-(stamp_s - correlated_time_s_) / c.time_constant_s), b = std::sqrt(1.0 - a * a);
    correlated_p_ = a * correlated_p_ + (b * c.position_m) * wp;
    correlated_v_ = a * correlated_v_ + (b * c.velocity_mps) * wv;
  }
  correlated_time_s_ = stamp_s;
  out.state.p_N_m += correlated_p_;
  out.state.v_N_mps += correlated_v_;
  // Outliers: a random one with its probability, or every one in a fault window.
  const double outlier_draw = outlier_draws_.uniform(0.0, 1.0);
  const Eigen::Vector3d direction = outlier_draws_.gaussian3(1.0), fault_direction = fault_draws_.gaussian3(1.0);
  out.outlier = false;
  if (outlier_draw < config_.outlier_probability && direction.norm() > 0.0) {
    out.state.p_N_m += config_.outlier_m * direction.normalized();
    out.outlier = true;
  }
  if ((fault_mask & kFaultEstimateOutlier) && fault_direction.norm() > 0.0) {
    out.state.p_N_m += fault_outlier_m * fault_direction.normalized();
    out.outlier = true;
  }
  if (fault_mask & kFaultEstimateNan) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.state.p_N_m.setConstant(nan);
    out.state.v_N_mps.setConstant(nan);
    out.state.q_NB.coeffs().setConstant(nan);
  }
  const bool dropped = dropout_draws_.uniform(0.0, 1.0) < config_.dropout_probability;
  return !dropped && !(fault_mask & kFaultEstimateDropout);
}

}  // namespace coni::sim
