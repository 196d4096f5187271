#include "coni/sim/target_imu.hpp"

#include <cmath>

#include "coni/common/rotation.hpp"
#include "coni/sim/faults.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::sim {

void VibrationConfig::visit(ConfigVisitor& v) {
  v.field("frequency_hz", frequency_hz, "of the vibration (an engine's or motor's); aliases above half the sample rate",
          Range::closed(0.0, 10000.0));
  v.field("accel_mps2", accel_mps2, "amplitude per axis on the specific force; 0 = off", Range::closed(0.0, 100.0));
  v.field("gyro_radps", gyro_radps, "amplitude per axis on the gyro", Range::closed(0.0, 10.0));
}


void ImuConfig::visit(ConfigVisitor& v) {
  v.field("rate_hz", rate_hz, "IMU sample rate", Range::closed(10.0, 2000.0));
  v.field("accel_noise_mps2", accel_noise_mps2, "1 sigma per axis on the specific force", Range::closed(0.0, 10.0));
  v.field("gyro_noise_radps", gyro_noise_radps, "1 sigma per axis on the body rate", Range::closed(0.0, 1.0));
  v.field("filter_window", filter_window, "samples in the moving-average filter (1: none)", Range::closed(1, 1000));
  v.field("estimate_beta", estimate_beta, "estimate beta from the filtered gyro (the paper feeds zero)");
  v.field("lever_arm_N_m", lever_arm_N_m, "where the IMU sits in N (the paper: at N's origin)", Range::within(10.0));
  v.field("misalignment_rad", misalignment_rad, "rotation vector from N's axes to the IMU's", Range::within(0.2));
  v.field("accel_scale_error", accel_scale_error, "the accelerometer reads (1 + this) times, per axis", Range::within(0.2));
  v.field("gyro_scale_error", gyro_scale_error, "the gyro reads (1 + this) times, per axis", Range::within(0.2));
  v.field("accel_bias_mps2", accel_bias_mps2, "accelerometer bias, per axis", Range::within(5.0));
  v.field("gyro_bias_radps", gyro_bias_radps, "gyro bias, per axis", Range::within(0.5));
  v.section("vibration", vibration, "a sinusoidal vibration at the engine's frequency");
  v.field("latency_s", latency_s, "the controller gets each filtered sample this much later", Range::closed(0.0, 1.0));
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
      accel_noise_(deriveSeed(seed, seed_streams::kImuAccelNoise)),
      gyro_noise_(deriveSeed(seed, seed_streams::kImuGyroNoise)),
      vibration_phases_(deriveSeed(seed, seed_streams::kImuVibrationPhases)),
      outlier_draws_(deriveSeed(seed, seed_streams::kImuOutliers)),
      accel_filter_(config.filter_window),
      gyro_filter_(config.filter_window),
      filtered_gyro_history_(static_cast<std::size_t>(config.filter_window) + 1, Eigen::Vector3d::Zero()) {
  validateConfig(config_);
  constexpr double kTwoPi = 6.283185307179586;
  for (int i = 0; i < 3; ++i) accel_phase_(i) = vibration_phases_.uniform(0.0, kTwoPi);
  for (int i = 0; i < 3; ++i) gyro_phase_(i) = vibration_phases_.uniform(0.0, kTwoPi);
  misalignment_ = quaternionFromRotationVector(config_.misalignment_rad);
}

mpc::FrameMotion TargetImu::exactAt(const TargetState& truth, const Eigen::Vector3d& r_N_m) {
  mpc::FrameMotion imu = truth.exactImu();
  // The point r fixed in N accelerates by beta x r + Omega x (Omega x r) more than N's origin.
  imu.specific_force_N_mps2 += truth.angular_accel_N_radps2.cross(r_N_m) + truth.rate_N_radps.cross(truth.rate_N_radps.cross(r_N_m));
  return imu;
}

void TargetImu::sample(const TargetState& truth, unsigned fault_mask, double outlier_accel_mps2, double outlier_gyro_radps) {
  const ImuConfig& c = config_;
  const bool lever = c.lever_arm_N_m.any();
  const mpc::FrameMotion exact = lever ? exactAt(truth, c.lever_arm_N_m) : truth.exactImu();
  Eigen::Vector3d f = exact.specific_force_N_mps2, w = exact.rate_N_radps;
  if (c.misalignment_rad.any()) {  // the reading is in the IMU's axes
    f = misalignment_.conjugate() * f;
    w = misalignment_.conjugate() * w;
  }
  f = f.cwiseProduct(Eigen::Vector3d::Ones() + c.accel_scale_error) + c.accel_bias_mps2;
  w = w.cwiseProduct(Eigen::Vector3d::Ones() + c.gyro_scale_error) + c.gyro_bias_radps;
  if (c.vibration.enabled()) {
    const double phase = 6.283185307179586 * c.vibration.frequency_hz * truth.time_s;
    for (int i = 0; i < 3; ++i) {
      f(i) += c.vibration.accel_mps2(i) * std::sin(phase + accel_phase_(i));
      w(i) += c.vibration.gyro_radps(i) * std::sin(phase + gyro_phase_(i));
    }
  }
  raw_.specific_force_N_mps2 = f + accel_noise_.gaussian3(c.accel_noise_mps2);
  raw_.rate_N_radps = w + gyro_noise_.gaussian3(c.gyro_noise_radps);
  raw_.angular_accel_N_radps2.setZero();
  const Eigen::Vector3d spike_f = outlier_draws_.gaussian3(1.0), spike_w = outlier_draws_.gaussian3(1.0);
  if ((fault_mask & kFaultImuOutlier) && spike_f.norm() > 0.0 && spike_w.norm() > 0.0) {
    raw_.specific_force_N_mps2 += outlier_accel_mps2 * spike_f.normalized();
    raw_.rate_N_radps += outlier_gyro_radps * spike_w.normalized();
  }
  sampled_ = !(fault_mask & kFaultImuDropout);
  if (sampled_) {
    raw_sample_ = {truth.time_s, truth.time_s + c.latency_s, raw_.specific_force_N_mps2, raw_.rate_N_radps};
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
  // The latency: deliver the newest filtered output at least latency_s old.
  if (c.latency_s == 0.0) {
    delivered_ = filtered_;
    return;
  }
  if (latency_queue_.empty()) delivered_ = filtered_;  // before the first delay has passed: as if it had run so
  latency_queue_.emplace_back(truth.time_s, filtered_);
  const double cutoff = truth.time_s - c.latency_s + 1e-9;
  while (latency_queue_.size() > 1 && latency_queue_[1].first <= cutoff) latency_queue_.pop_front();
  if (latency_queue_.front().first <= cutoff) delivered_ = latency_queue_.front().second;
}

}  // namespace coni::sim
