#pragma once
// The target IMU stream smoothed for the controller's horizon: Omega and beta = dOmega/dt
// from the gyro, f from the accelerometer (docs/estimator.md, "Frame motion and beta").
// Each is a per-axis Kalman filter on a signal and its slope (the slope a random walk):
// the value follows a ramp with no lag, the slope lags by slopeLag_s().
#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"

namespace coni::estimation {

struct FrameFilterConfig {
  double gyro_sigma_radps = 0.044;             // 1 sigma per axis of one gyro sample
  double beta_rate_noise_radps3_rthz = 0.1;    // white noise driving d(beta)/dt: larger follows faster, noisier
  double accel_sigma_mps2 = 0.025;             // 1 sigma per axis of one accelerometer sample
  double f_slope_rate_noise_mps4_rthz = 1.0;   // white noise driving d^2 f / dt^2
  void visit(ConfigVisitor& v);  // every field's range
};

// x = [s, s_dot] per axis, s_dot a random walk of density q; a sample measures s with sigma r.
// Allocates nothing.
class SlopeFilter {
 public:
  SlopeFilter(double sample_sigma, double slope_rate_noise_rthz);
  void add(double t_s, const Eigen::Vector3d& sample);  // a t_s not after the last is ignored; the caller checks finiteness
  void reset() { count_ = 0; }
  bool ready() const { return count_ > 0; }
  double time_s() const { return t_s_; }
  const Eigen::Vector3d& value() const { return value_; }
  const Eigen::Vector3d& slope() const { return slope_; }

  // Steady-state gains (a, b) at a fixed sample period: value += a r, slope += (b / period) r.
  Eigen::Vector2d steadyGains(double period_s) const;
  // Low-frequency lag of the slope at that period: period (a / b - 1/2) (the value's is zero).
  double slopeLag_s(double period_s) const;

 private:
  double r2_, q2_;
  Eigen::Matrix2d P_ = Eigen::Matrix2d::Zero();
  Eigen::Vector3d value_ = Eigen::Vector3d::Zero(), slope_ = Eigen::Vector3d::Zero();
  double t_s_ = 0.0;
  long count_ = 0;
};

class FrameMotionFilter {
 public:
  explicit FrameMotionFilter(const FrameFilterConfig& config);  // throws InputError for an invalid config
  // One raw sample's f and Omega (its beta is ignored), stamped with the time it describes
  // (a time not after the last is ignored).
  void add(double t_s, const mpc::FrameMotion& raw);
  void reset();
  bool ready() const { return rate_.ready(); }
  double time_s() const { return rate_.time_s(); }
  // f, Omega, beta at the newest sample, Omega carried to t_s by the horizon assumption
  // (frameAfter): f and beta held.
  mpc::FrameMotion at(double t_s) const;
  double betaLag_s(double period_s) const { return rate_.slopeLag_s(period_s); }

 private:
  SlopeFilter rate_, force_;
};

}  // namespace coni::estimation
