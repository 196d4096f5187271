#pragma once
// The relative-state estimator (docs/estimator.md): a multiplicative EKF on the relative
// model that fuses the delayed relative estimate with the target IMU and the commands sent,
// and predicts its output over the known delays. Delayed measurements are fused exactly by
// rolling back to their stamp in a ring of past states and re-propagating. All buffers are
// sized at construction: no call after it allocates, throws, or returns a non-finite value.
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/estimation/error_state.hpp"
#include "coni/estimation/frame_filter.hpp"

namespace coni::estimation {

// The defaults are the ones the controller flies (docs/estimator.md, docs/onboard.md give the
// measurements): they are tuned for flight, where the bias also holds the thrust-scale error
// (initial_bias_sigma_mps2), drag in a steady wind turns in N at the target's yaw rate
// (bias_walk_mps3_rthz, estimate_world_bias) and the rate loop does not follow w exactly
// (rate_noise_radps_rthz).
struct EstimatorConfig {
  double measurement_latency_s = 0.0;      // addMeasurementReceived(): the measurement describes this long before arrival
  double imu_latency_s = 0.0;              // addImuReceived(): the sample describes this long before arrival
  double position_sigma_m = 0.025;         // measurement noise, 1 sigma per axis
  double velocity_sigma_mps = 0.025;       // 1 sigma per axis
  double attitude_sigma_rad = 0.044;       // per axis of the rotation vector
  double gate_probability = 0.9995;        // chi-square gate: share of consistent measurements accepted; 1: no gate
  int reset_after_rejections = 15;         // this many rejections in a row re-anchor the filter at the last one
  double accel_noise_mps2_rthz = 0.1;      // process noise: white acceleration on v
  double rate_noise_radps_rthz = 0.3;      // process noise: white body rate on the attitude (rate-loop error)
  bool estimate_bias = true;               // the specific-force bias state (absorbs IMU bias, thrust scale, drag)
  double bias_walk_mps3_rthz = 1.0;        // white noise driving d(bias)/dt
  bool estimate_world_bias = true;         // a second bias, constant in W (drag in a steady wind): turns in N as -Omega x b_W
  double world_bias_walk_mps3_rthz = 0.15;  // white noise driving its rate in W (gusts)
  double initial_world_bias_sigma_mps2 = 1.0;  // its sigma at a (re)start
  double initial_velocity_sigma_mps = 2.0; // at a (re)start from a measurement without velocity
  double initial_bias_sigma_mps2 = 1.0;    // at a (re)start
  std::string frame_source = "filtered";   // Omega for prediction and output: filtered (frame filter) or raw (samples)
  double max_step_s = 0.005;               // longest RK4 step of the prediction
  double measurement_timeout_s = 0.2;      // status predicting when the newest fused measurement is older
  double max_imu_gap_s = 0.1;              // a longer gap between IMU samples resets the filter
  double max_extrapolation_s = 0.25;       // output predicted at most this far past the newest IMU sample
  double max_position_sigma_m = 5.0;       // a larger position sigma means diverged: reset
  double max_range_m = 1000.0;             // |p| beyond: diverged (and a measurement beyond: invalid)
  double max_speed_mps = 100.0;            // |v| beyond: diverged (and a measurement beyond: invalid)
  double max_specific_force_mps2 = 160.0;  // an IMU sample or command beyond is invalid (16 g: a MEMS range)
  double max_rate_radps = 35.0;            // an IMU sample or command beyond is invalid (2000 deg/s)
  int imu_history = 128;                   // IMU samples (states) kept for roll-back: 0.64 s at 200 Hz
  int measurement_history = 32;            // measurements kept for re-fusion after a roll-back
  int command_history = 128;               // commands kept
  FrameFilterConfig frame;                 // f, Omega, beta for the output
  void visit(ConfigVisitor& v);  // every field's range
  void validate() const;         // frame_source known
};

enum class EstimatorStatus {
  kUninitialised,  // no measurement fused since start or the last reset: the state is the newest raw measurement (or zero)
  kTracking,       // a measurement fused within measurement_timeout_s
  kPredicting,     // none within it: prediction only, covariance growing
  kImuStale,       // the newest IMU sample is more than max_extrapolation_s old: predicted only that far
};
const char* estimatorStatusName(EstimatorStatus status);

enum class ResetReason { kNone, kDiverged, kNonFinite, kRejectionStreak, kImuGap };
const char* resetReasonName(ResetReason reason);

struct EstimatorCounts {
  long imu_samples = 0;            // fused into the prediction
  long measurements_accepted = 0;  // by the gate (a (re)start counts here too)
  long measurements_rejected = 0;  // by the chi-square gate
  long measurements_too_old = 0;   // stamped before the history or the last reset: dropped
  long invalid_inputs = 0;         // a NaN, Inf or value out of its range in any input or time: ignored
  long out_of_order_imu = 0;       // IMU samples not newer than the newest: ignored
  long resets = 0;
  ResetReason last_reset = ResetReason::kNone;
  double last_reset_s = 0.0;       // the time it applied to (0 before any)
};

struct EstimatorOutput {
  EstimatorStatus status = EstimatorStatus::kUninitialised;
  double t_s = 0.0;                // the time described: asked + forward_delay_s (less when kImuStale)
  mpc::RelativeState state;
  mpc::FrameMotion frame;          // f - bias, Omega, beta at t_s: for the controller's horizon
  Eigen::Vector3d specific_force_bias_N_mps2 = Eigen::Vector3d::Zero();  // the whole bias removed from f: b + b_W
  Eigen::Vector3d world_bias_N_mps2 = Eigen::Vector3d::Zero();  // its part constant in W, b_W (zero without the state)
  ErrorVector covariance_diagonal = ErrorVector::Zero();  // of [p, v, dtheta, bias, world bias]
  double since_measurement_s = 0.0;  // t_s - stamp of the newest fused measurement (0 when uninitialised)
  EstimatorCounts counts;
  bool valid() const { return status != EstimatorStatus::kUninitialised; }
};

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
  // The velocity is dp/dt taken in N (docs/conventions.md), not R_NW (tdot_B - tdot_N): on a
  // turning target the two differ by Omega x p (1.4 m/s at 2 m and 0.71 rad/s), which no
  // single measurement shows; the filter then starts on the wrong velocity and the gate rejects
  // what follows in streaks, each ending in a re-anchor.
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
    // The prediction to this stamp from the node before, before the measurements stamped at
    // it are fused and the frame's jump: a late measurement stamped at this node restarts
    // here instead of predicting the segment again (the same computation, the same result).
    FilterState prior_state;
    ErrorMatrix prior_P;
    bool prior_valid;  // computed from the node before as it now is (and the filter started there)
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

  // The three histories are rings: entry i (0 the oldest) sits `start` places on, and
  // dropping the oldest moves the start, not the entries. i < the ring's size.
  static int ringIndex(int start, int i, int size) { return start + i < size ? start + i : start + i - size; }
  Node& node(int i) { return nodes_[ringIndex(node_start_, i, node_capacity_)]; }
  const Node& node(int i) const { return nodes_[ringIndex(node_start_, i, node_capacity_)]; }
  Measurement& measurement(int i) { return measurements_[ringIndex(measurement_start_, i, measurement_capacity_)]; }
  const Measurement& measurement(int i) const {
    return measurements_[ringIndex(measurement_start_, i, measurement_capacity_)];
  }
  StoredCommand& storedCommand(int i) { return commands_[ringIndex(command_start_, i, command_capacity_)]; }
  const StoredCommand& storedCommand(int i) const { return commands_[ringIndex(command_start_, i, command_capacity_)]; }
  void dropOldestMeasurements(int count);
  void dropOldestCommands(int count);
  FrameLine segmentFrame(int j) const;        // between node j and j + 1
  FrameLine extrapolationFrame() const;       // past the newest node
  // (s, P) from t_from to t_to, the covariance read from P_from (P itself, or a node's that
  // stays as it is: no copy of it first) and written to P.
  void predict(FilterState& s, const ErrorMatrix& P_from, ErrorMatrix& P, double t_from, double t_to,
               const FrameLine& frame) const;
  // Fuses (or re-fuses, by its recorded decision) a measurement into (s, P); starts an invalid filter.
  void fuse(Measurement& m, FilterState& s, ErrorMatrix& P, bool& valid);
  bool update(const Measurement& m, FilterState& s, ErrorMatrix& P, bool gate) const;
  void anchor(const Measurement& m, FilterState& s, ErrorMatrix& P) const;
  bool sane(const FilterState& s, const ErrorMatrix& P) const;
  // Recomputes every node after `from`; with from_prior, node from + 1 from its prior (valid
  // only when nothing stamped before it changed).
  void rebuild(int from, bool from_prior = false);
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
  int node_capacity_, node_start_ = 0, node_count_ = 0;
  std::vector<Measurement> measurements_;     // sorted by stamp
  int measurement_capacity_, measurement_start_ = 0, measurement_count_ = 0;
  std::vector<StoredCommand> commands_;       // sorted by apply time
  int command_capacity_, command_start_ = 0, command_count_ = 0;
  double floor_s_ = -1e300;                   // measurements stamped at or before it are too old
  int rejection_streak_ = 0;
  double newest_fused_s_ = 0.0;               // stamp of the newest measurement fused (accepted or anchor)
  bool have_raw_ = false;
  double newest_raw_s_ = -1e300;
  mpc::RelativeState newest_raw_;             // the newest valid measurement, for the uninitialised output
  EstimatorCounts counts_;
  EstimatorOutput last_output_;               // answered again for a non-finite time
};

}  // namespace coni::estimation
