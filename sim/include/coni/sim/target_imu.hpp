#pragma once
// The target's IMU: specific force and gyro, sampled at its own rate, with Gaussian noise and
// the paper's moving-average filter. In the paper it sits at N's origin with N's axes and
// has no error but its noise; the realistic profile adds a lever arm (the IMU at r in N reads
// f + beta x r + Omega x (Omega x r)), misalignment, scale error, bias, vibration at the
// engine's frequency and a latency.
// Each field's range is declared with its doc in visit() (`coni sim-config` prints both).
#include <cstdint>
#include <deque>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/random.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

// A sinusoidal vibration per axis at one frequency, each axis its own (seeded) phase.
struct VibrationConfig {
  double frequency_hz = 0.0;  // above half the sample rate it aliases, as on a real IMU
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  // amplitude per axis; 0 = off
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
  void visit(ConfigVisitor& v);
  bool enabled() const { return accel_mps2.any() || gyro_radps.any(); }
};

struct ImuConfig {
  double rate_hz = 200.0;            // a whole number of simulation steps
  double accel_noise_mps2 = 0.025;   // 1 sigma per axis, on the specific force
  double gyro_noise_radps = 0.044;   // 1 sigma per axis, on Omega
  int filter_window = 10;            // samples in the moving average; 1 = no filter
  bool estimate_beta = false;        // beta from the filtered gyro; the paper feeds zero
  Eigen::Vector3d lever_arm_N_m = Eigen::Vector3d::Zero();       // where the IMU is in N
  Eigen::Vector3d misalignment_rad = Eigen::Vector3d::Zero();    // rotation vector from N's axes to the IMU's
  Eigen::Vector3d accel_scale_error = Eigen::Vector3d::Zero();   // reads (1 + this) times, per axis
  Eigen::Vector3d gyro_scale_error = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  VibrationConfig vibration;
  double latency_s = 0.0;            // the controller gets the filtered sample this much later
  void visit(ConfigVisitor& v);
};

// One raw sample with its time, for an estimator.
struct ImuSample {
  double stamp_s = 0.0;    // when it was taken
  double arrival_s = 0.0;  // stamp + latency
  Eigen::Vector3d specific_force_mps2 = Eigen::Vector3d::Zero();  // in the IMU's axes (N's, misaligned)
  Eigen::Vector3d rate_radps = Eigen::Vector3d::Zero();
};

// Moving average of the last `window` vectors (fewer until that many have arrived).
// Allocates only at construction.
class MovingAverage {
 public:
  explicit MovingAverage(int window);
  Eigen::Vector3d push(const Eigen::Vector3d& sample);
  Eigen::Vector3d average() const;
  int window() const { return static_cast<int>(buffer_.size()); }

 private:
  std::vector<Eigen::Vector3d> buffer_;
  int count_ = 0, next_ = 0;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
};

class TargetImu {
 public:
  TargetImu(const ImuConfig& config, std::uint64_t seed);
  // Takes one sample of the truth at truth.time_s (call at rate_hz). `fault_mask`
  // (sim/faults.hpp): a dropout takes none, an outlier adds a spike of the given size.
  void sample(const TargetState& truth, unsigned fault_mask = 0, double outlier_accel_mps2 = 0.0,
              double outlier_gyro_radps = 0.0);
  double period_s() const { return 1.0 / config_.rate_hz; }
  // The newest raw sample (beta zero), and the filtered one that the controller gets (latency_s old).
  const mpc::FrameMotion& raw() const { return raw_; }
  const mpc::FrameMotion& filtered() const { return delivered_; }
  const ImuSample& rawSample() const { return raw_sample_; }
  bool sampled() const { return sampled_; }  // the last sample() took a sample (no dropout)
  // What an exact IMU at the configured lever arm, with N's axes, reads.
  static mpc::FrameMotion exactAt(const TargetState& truth, const Eigen::Vector3d& r_N_m);

 private:
  ImuConfig config_;
  RandomStream accel_noise_, gyro_noise_, vibration_phases_, outlier_draws_;
  Eigen::Vector3d accel_phase_, gyro_phase_;
  Eigen::Quaterniond misalignment_;
  std::deque<std::pair<double, mpc::FrameMotion>> latency_queue_;
  mpc::FrameMotion delivered_;
  ImuSample raw_sample_;
  bool sampled_ = false;
  MovingAverage accel_filter_, gyro_filter_;
  std::vector<Eigen::Vector3d> filtered_gyro_history_;  // ring of window + 1, for beta
  int history_count_ = 0, history_next_ = 0;
  mpc::FrameMotion raw_, filtered_;
};

}  // namespace coni::sim
