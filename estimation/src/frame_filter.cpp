#include "coni/estimation/frame_filter.hpp"

#include <cmath>

namespace coni::estimation {
namespace {

// The slope's prior at the first sample: what its random walk spreads over one second.
constexpr double kSlopePriorSeconds = 1.0;

// Kalman predict over dt for x = [s, s_dot] with white noise of PSD q2 on s_ddot.
Eigen::Matrix2d predictCovariance(const Eigen::Matrix2d& P, double dt, double q2) {
  Eigen::Matrix2d F;
  F << 1.0, dt, 0.0, 1.0;
  Eigen::Matrix2d Q;
  Q << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  return F * P * F.transpose() + q2 * Q;
}

}  // namespace

void FrameFilterConfig::visit(ConfigVisitor& v) {
  v.field("gyro_sigma_radps", gyro_sigma_radps, "1 sigma per axis of one target gyro sample", Range::openLow(0.0, 10.0));
  v.field("beta_rate_noise_radps3_rthz", beta_rate_noise_radps3_rthz,
          "white noise driving d(beta)/dt (rad/s^3 per root Hz): larger follows faster, with more noise",
          Range::openLow(0.0, 1000.0));
  v.field("accel_sigma_mps2", accel_sigma_mps2, "1 sigma per axis of one target accelerometer sample",
          Range::openLow(0.0, 100.0));
  v.field("f_slope_rate_noise_mps4_rthz", f_slope_rate_noise_mps4_rthz,
          "white noise driving d^2 f / dt^2 (m/s^4 per root Hz)", Range::openLow(0.0, 10000.0));
}

SlopeFilter::SlopeFilter(double sample_sigma, double slope_rate_noise_rthz)
    : r2_(sample_sigma * sample_sigma), q2_(slope_rate_noise_rthz * slope_rate_noise_rthz) {}

void SlopeFilter::add(double t_s, const Eigen::Vector3d& sample) {
  if (count_ > 0 && !(t_s > t_s_)) return;  // time must move forward
  if (count_ == 0) {
    value_ = sample;
    slope_.setZero();
    P_ << r2_, 0.0, 0.0, q2_ * kSlopePriorSeconds;
  } else {
    const double dt = t_s - t_s_;
    P_ = predictCovariance(P_, dt, q2_);
    value_ += dt * slope_;
    // The three axes share one covariance: same noise, same times.
    const double s = P_(0, 0) + r2_;
    const Eigen::Vector2d K = P_.col(0) / s;
    const Eigen::Vector3d innovation = sample - value_;
    value_ += K(0) * innovation;
    slope_ += K(1) * innovation;
    P_ -= K * P_.row(0);
    P_ = 0.5 * (P_ + P_.transpose()).eval();
  }
  t_s_ = t_s;
  ++count_;
}

Eigen::Vector2d SlopeFilter::steadyGains(double period_s) const {
  // The Riccati recursion converges geometrically; iterate until the gains stop moving.
  Eigen::Matrix2d P;
  P << r2_, 0.0, 0.0, q2_ * kSlopePriorSeconds;
  Eigen::Vector2d gains = Eigen::Vector2d::Zero();
  for (int i = 0; i < 1000000; ++i) {
    const Eigen::Matrix2d predicted = predictCovariance(P, period_s, q2_);
    const Eigen::Vector2d K = predicted.col(0) / (predicted(0, 0) + r2_);
    P = predicted - K * predicted.row(0);
    const Eigen::Vector2d next(K(0), K(1) * period_s);
    if ((next - gains).cwiseAbs().maxCoeff() < 1e-15 * next.cwiseAbs().maxCoeff()) return next;
    gains = next;
  }
  return gains;
}

double SlopeFilter::slopeLag_s(double period_s) const {
  // The slope's transfer function is (b / h) z (z - 1) / (z^2 - (2 - a - b) z + 1 - a);
  // expanded at z = exp(s h) its phase against s is -s h (a / b - 1/2) to first order.
  const Eigen::Vector2d g = steadyGains(period_s);
  return period_s * (g(0) / g(1) - 0.5);
}

FrameMotionFilter::FrameMotionFilter(const FrameFilterConfig& config)
    : rate_(config.gyro_sigma_radps, config.beta_rate_noise_radps3_rthz),
      force_(config.accel_sigma_mps2, config.f_slope_rate_noise_mps4_rthz) {
  validateConfig(config);
}

void FrameMotionFilter::add(double t_s, const mpc::FrameMotion& raw) {
  rate_.add(t_s, raw.rate_N_radps);
  force_.add(t_s, raw.specific_force_N_mps2);
}

void FrameMotionFilter::reset() {
  rate_.reset();
  force_.reset();
}

mpc::FrameMotion FrameMotionFilter::at(double t_s) const {
  mpc::FrameMotion frame;
  if (!ready()) return frame;
  frame.specific_force_N_mps2 = force_.value();
  frame.rate_N_radps = rate_.value();
  frame.angular_accel_N_radps2 = rate_.slope();
  return mpc::frameAfter(frame, t_s - rate_.time_s());
}

}  // namespace coni::estimation
