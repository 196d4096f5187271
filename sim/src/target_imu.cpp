#include "coni/sim/target_imu.hpp"

#include <cmath>

namespace coni::sim {

void ImuConfig::visit(ConfigVisitor& v) {
  v.field("rate_hz", rate_hz, "IMU sample rate");
  v.field("accel_noise_mps2", accel_noise_mps2, "1 sigma per axis on the specific force");
  v.field("gyro_noise_radps", gyro_noise_radps, "1 sigma per axis on the body rate");
  v.field("filter_window", filter_window, "samples in the moving-average filter (1: none)");
  v.field("estimate_beta", estimate_beta, "estimate beta from the filtered gyro (the paper feeds zero)");
}

void ImuConfig::validate() const {
  requireField(rate_hz > 0.0, "imu.rate_hz", "> 0", rate_hz);
  requireField(accel_noise_mps2 >= 0.0, "imu.accel_noise_mps2", ">= 0", accel_noise_mps2);
  requireField(gyro_noise_radps >= 0.0, "imu.gyro_noise_radps", ">= 0", gyro_noise_radps);
  requireField(filter_window >= 1 && filter_window <= 10000, "imu.filter_window", "in [1, 10000]", filter_window);
}

MovingAverage::MovingAverage(int window) : buffer_(static_cast<std::size_t>(window), Eigen::Vector3d::Zero()) {}

Eigen::Vector3d MovingAverage::push(const Eigen::Vector3d& sample) {
  if (count_ == window()) {
    sum_ -= buffer_[next_];
  } else {
    ++count_;
  }
  buffer_[next_] = sample;
  sum_ += sample;
  next_ = (next_ + 1) % window();
  // The running sum drifts by round-off; resum once a lap so that it never accumulates.
  if (next_ == 0) {
    sum_.setZero();
    for (const auto& value : buffer_) sum_ += value;
  }
  return average();
}

Eigen::Vector3d MovingAverage::average() const {
  return count_ == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(sum_ / count_);
}

TargetImu::TargetImu(const ImuConfig& config, std::uint64_t seed)
    : config_(config),
      accel_noise_(deriveSeed(seed, 201)),
      gyro_noise_(deriveSeed(seed, 202)),
      accel_filter_(config.filter_window),
      gyro_filter_(config.filter_window),
      filtered_gyro_history_(static_cast<std::size_t>(config.filter_window) + 1, Eigen::Vector3d::Zero()) {
  config_.validate();
}

void TargetImu::sample(const TargetState& truth) {
  const mpc::FrameMotion exact = truth.exactImu();
  raw_.specific_force_N_mps2 = exact.specific_force_N_mps2 + accel_noise_.gaussian3(config_.accel_noise_mps2);
  raw_.rate_N_radps = exact.rate_N_radps + gyro_noise_.gaussian3(config_.gyro_noise_radps);
  raw_.angular_accel_N_radps2.setZero();
  filtered_.specific_force_N_mps2 = accel_filter_.push(raw_.specific_force_N_mps2);
  filtered_.rate_N_radps = gyro_filter_.push(raw_.rate_N_radps);
  filtered_.angular_accel_N_radps2.setZero();

  // beta: slope of the filtered gyro over one filter window (the newest vs. `window` ago).
  const int ring = static_cast<int>(filtered_gyro_history_.size());
  filtered_gyro_history_[history_next_] = filtered_.rate_N_radps;
  history_next_ = (history_next_ + 1) % ring;
  if (history_count_ < ring) ++history_count_;
  if (config_.estimate_beta && history_count_ == ring) {
    const Eigen::Vector3d& oldest = filtered_gyro_history_[history_next_];
    filtered_.angular_accel_N_radps2 = (filtered_.rate_N_radps - oldest) * (config_.rate_hz / (ring - 1));
  }
}

}  // namespace coni::sim
