#pragma once
// The target's IMU at N's origin: specific force and gyro in N, sampled at its own rate,
// with Gaussian noise, and the paper's moving-average filter.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/random.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

struct ImuConfig {
  double rate_hz = 200.0;
  double accel_noise_mps2 = 0.025;   // 1 sigma per axis, on the specific force
  double gyro_noise_radps = 0.044;   // 1 sigma per axis, on Omega
  int filter_window = 10;            // samples in the moving average; 1 = no filter
  bool estimate_beta = false;        // beta from the filtered gyro; the paper feeds zero
  void visit(ConfigVisitor& v);
  void validate() const;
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
  // Takes one sample of the truth (call at rate_hz).
  void sample(const TargetState& truth);
  double period_s() const { return 1.0 / config_.rate_hz; }
  // The newest raw sample (beta zero), and the filtered one that the controller gets.
  const mpc::FrameMotion& raw() const { return raw_; }
  const mpc::FrameMotion& filtered() const { return filtered_; }

 private:
  ImuConfig config_;
  RandomStream accel_noise_, gyro_noise_;
  MovingAverage accel_filter_, gyro_filter_;
  std::vector<Eigen::Vector3d> filtered_gyro_history_;  // ring of window + 1, for beta
  int history_count_ = 0, history_next_ = 0;
  mpc::FrameMotion raw_, filtered_;
};

}  // namespace coni::sim
