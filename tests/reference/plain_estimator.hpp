#pragma once
// The relative-state estimator as it was before its covariance products were made to use
// the transition's structure (dense 15 x 15 products through Eigen's general GEMM), kept
// verbatim for tests only: the fast estimator in estimation/ must give the same estimates
// to round-off (tests/test_estimation_fast.cpp).
#include "coni/estimation/relative_state_estimator.hpp"

namespace coni::estimation::plain {

// estimation::predictStep with the error-coordinate map as dense products.
FilterState predictStep(const FilterState& state, const mpc::InputVector& u, const mpc::FrameMotion& frame, double h_s,
                        ErrorMatrix* Phi = nullptr);

// The Kalman update as the estimator makes it (H formed, the Joseph form and the attitude's
// re-expression as dense products), for estimation::kalmanUpdate's arguments.
bool kalmanUpdate(FilterState& s, ErrorMatrix& P, bool with_velocity, const Eigen::Matrix<double, 9, 1>& y,
                  const Eigen::Matrix<double, 9, 1>& r2, double gate);
// v and P following a step of Omega, P = J P J' with J formed.
void followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump);

class RelativeStateEstimator {
 public:
  // The config is the filter's tuning; the two inputs beside it come from the loop it serves:
  // the output is predicted `forward_delay_s` past the time asked (when the next command
  // applies, in [0, 0.5] s), and the prediction models the rotor drag `rotor_drag_B_per_s` (in
  // B, mass-normalised 1/s, each in [0, 2]; mpc::FrameMotion::drag_N_per_s at the predicted
  // attitude), the same as the MPC's. Throws InputError for an invalid config or input.
  explicit RelativeStateEstimator(const EstimatorConfig& config, double forward_delay_s = 0.0,
                                  const Eigen::Vector3d& rotor_drag_B_per_s = Eigen::Vector3d::Zero());
  const EstimatorConfig& config() const { return config_; }
  double forwardDelay_s() const { return forward_delay_s_; }

  // A target IMU sample (raw: its beta is ignored), stamped with the time it describes.
  void addImu(double stamp_s, const mpc::FrameMotion& imu) noexcept;
  // The command the controller sent, stamped with the time it takes effect.
  void addCommand(double apply_s, const mpc::Command& command) noexcept;
  // A relative measurement, stamped with the time it describes; its velocity ignored unless has_velocity.
  void addMeasurement(double stamp_s, const mpc::RelativeState& measured, bool has_velocity) noexcept;
  // The same, stamped on arrival minus the configured latency.
  void addImuReceived(double received_s, const mpc::FrameMotion& imu) noexcept;
  void addMeasurementReceived(double received_s, const mpc::RelativeState& measured, bool has_velocity) noexcept;

  // The state predicted to t_s + forward_delay_s, with the frame motion, covariance and counts.
  EstimatorOutput estimate(double t_s) noexcept;
  const EstimatorCounts& counts() const { return counts_; }

 private:
  enum class Decision { kUndecided, kAccepted, kRejected, kReanchor };  // the gate decides once
  struct Node {  // the posterior at an IMU sample's stamp, given every measurement stamped up to it
    double t_s;
    mpc::FrameMotion raw;       // the sample (beta zero)
    Eigen::Vector3d omega_filtered_N_radps, beta_filtered_N_radps2;  // the frame filter after it
    FilterState state;
    ErrorMatrix P;
    bool valid;
  };
  struct Measurement {
    double t_s;
    mpc::RelativeState z;
    bool has_velocity;
    Decision decision;
  };
  struct StoredCommand {
    double apply_s;
    mpc::InputVector u;
  };
  // The frame the prediction sees over a segment: f(t) = f0 + f_slope (t - t0),
  // Omega(t) = omega0 + beta (t - t0).
  struct FrameLine {
    double t0_s;
    Eigen::Vector3d f0, f_slope, omega0, beta;
  };

  Node& node(int i) { return nodes_[(node_start_ + i) % nodes_.size()]; }
  const Node& node(int i) const { return nodes_[(node_start_ + i) % nodes_.size()]; }
  FrameLine segmentFrame(int j) const;        // between node j and j + 1
  FrameLine extrapolationFrame() const;       // past the newest node
  void predict(FilterState& s, ErrorMatrix& P, double t_from, double t_to, const FrameLine& frame) const;
  // At node j + 1 the frame's Omega may jump (the frame filter's correction): v follows.
  void followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump) const;
  // Fuses (or re-fuses, by its recorded decision) a measurement into (s, P); starts an invalid filter.
  void fuse(Measurement& m, FilterState& s, ErrorMatrix& P, bool& valid);
  bool update(const Measurement& m, FilterState& s, ErrorMatrix& P, bool gate) const;
  void anchor(const Measurement& m, FilterState& s, ErrorMatrix& P) const;
  bool sane(const FilterState& s, const ErrorMatrix& P) const;
  void rebuild(int from);                     // recompute every node after `from`
  int lastNodeBefore(double t_s) const;       // the newest node with t < t_s, -1 when none
  void reset(ResetReason reason, double t_s);  // every node invalid; the next measurement restarts
  void dropOldestNode();
  int activeCommand(double t_s) const;        // the last applying at or before t_s, -1 when none
  EstimatorOutput uninitialisedOutput(double t_s) const;
  bool plausible(const mpc::FrameMotion& imu) const;

  EstimatorConfig config_;
  double forward_delay_s_;
  Eigen::Vector3d rotor_drag_B_per_s_;
  bool filtered_frame_;
  bool drag_;  // the prediction models rotor drag
  double gate_with_velocity_, gate_without_velocity_;
  FrameMotionFilter frame_filter_;
  std::vector<Node> nodes_;
  int node_start_ = 0, node_count_ = 0;
  std::vector<Measurement> measurements_;     // sorted by stamp
  int measurement_count_ = 0;
  std::vector<StoredCommand> commands_;       // sorted by apply time
  int command_count_ = 0;
  double floor_s_ = -1e300;                   // measurements stamped at or before it are too old
  int rejection_streak_ = 0;
  double newest_fused_s_ = 0.0;               // stamp of the newest measurement fused (accepted or anchor)
  bool have_raw_ = false;
  double newest_raw_s_ = -1e300;
  mpc::RelativeState newest_raw_;             // the newest valid measurement, for the uninitialised output
  EstimatorCounts counts_;
  EstimatorOutput last_output_;               // answered again for a non-finite time
};

}  // namespace coni::estimation::plain
