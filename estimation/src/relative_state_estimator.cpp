#include "coni/estimation/relative_state_estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "coni/common/rotation.hpp"
#include "kernels.hpp"

namespace coni::estimation {
namespace {

// Intervals shorter than this are not integrated (a command or stamp that falls a rounding
// error after another): the state moves by less than 1e-9 of its rate.
constexpr double kTinyStep_s = 1e-9;

const EstimatorConfig& validated(const EstimatorConfig& config, double forward_delay_s, const Eigen::Vector3d& rotor_drag_B_per_s) {
  validateConfig(config);
  // The inputs beside the config, from the loop the estimator serves.
  requireField(forward_delay_s >= 0.0 && forward_delay_s <= 0.5, "forward delay", "in [0, 0.5] s", forward_delay_s);
  requireField(config.max_extrapolation_s > config.imu_latency_s + forward_delay_s, "max_extrapolation_s",
               "above imu_latency_s + the forward delay (" + formatNumber(forward_delay_s) + " s)", config.max_extrapolation_s);
  requireEach(rotor_drag_B_per_s, 0.0, 2.0, "rotor drag", "in [0, 2] 1/s on each axis");
  return config;
}

// A covariance copied four doubles an instruction in the AVX2 build (a whole copy at once,
// std::memcpy, is inlined as rep movsq: eight bytes an instruction, 225 of them).
CONI_EST_INLINE void copyCovarianceArraysBody(const double* from, double* to) {
#pragma GCC unroll 56
  for (int i = 0; i < 56; ++i) kernels::store(to + 4 * i, kernels::load(from + 4 * i));
  to[kErrorSize * kErrorSize - 1] = from[kErrorSize * kErrorSize - 1];
}
CONI_EST_VARIANTS(void, copyCovarianceArrays, (const double* from, double* to), (from, to))

void copyCovariance(const ErrorMatrix& from, ErrorMatrix& to) { copyCovarianceArrays(from.data(), to.data()); }

double gateThreshold(int dof, double probability) {
  return probability >= 1.0 ? std::numeric_limits<double>::infinity() : chiSquareQuantile(dof, probability);
}

}  // namespace

const char* estimatorStatusName(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::kUninitialised: return "uninitialised";
    case EstimatorStatus::kTracking: return "tracking";
    case EstimatorStatus::kPredicting: return "predicting";
    case EstimatorStatus::kImuStale: return "imu-stale";
  }
  return "unknown";
}

const char* resetReasonName(ResetReason reason) {
  switch (reason) {
    case ResetReason::kNone: return "none";
    case ResetReason::kDiverged: return "diverged";
    case ResetReason::kNonFinite: return "non-finite";
    case ResetReason::kRejectionStreak: return "rejection-streak";
    case ResetReason::kImuGap: return "imu-gap";
  }
  return "unknown";
}

// Why the defaults are what they are, measured in flight (docs/onboard.md). The bias starts
// wide: it holds the thrust-scale error too (8 % of hover, 0.8 m/s^2, in the realistic
// profile), which 0.3 m/s^2 would take seconds to reach. It walks fast: drag in a wind
// constant in W turns in N at the target's yaw rate (0.9 m/s^2 turning at 0.71 rad/s), which
// 0.05 m/s^3/sqrt(Hz) follows late (e_true 0.14 against 0.034 m with 1.0, drag and wind alone).
// Faster is not better: behind 0.3 s of estimate latency the bias is barely observable, and
// e_true grows from 0.054 m with 1 to 0.117 with 1.5 and 0.49 with 3. The rate noise is wide:
// the rate loop does not follow w exactly (its gyro bias, a centre-of-gravity torque), and at
// 0.03 the gate rejects good measurements and the filter resets. The W-fixed bias follows
// drag in a steady wind where the walk in N cannot (the realistic Table I's rows 9-12: e_true
// 7 to 9 % lower with it and the controller's turn_world_bias).
void EstimatorConfig::visit(ConfigVisitor& v) {
  v.field("measurement_latency_s", measurement_latency_s, "addMeasurementReceived: a measurement describes this long before it arrives",
          Range::closed(0.0, 1.0));
  v.field("imu_latency_s", imu_latency_s, "addImuReceived: an IMU sample describes this long before it arrives",
          Range::closed(0.0, 1.0));
  v.field("position_sigma_m", position_sigma_m, "measurement noise on p, 1 sigma per axis", Range::openLow(0.0, 10.0));
  v.field("velocity_sigma_mps", velocity_sigma_mps, "measurement noise on v, 1 sigma per axis", Range::openLow(0.0, 10.0));
  v.field("attitude_sigma_rad", attitude_sigma_rad, "measurement noise on the attitude, 1 sigma per axis of the rotation vector",
          Range::openLow(0.0, 1.0));
  v.field("gate_probability", gate_probability, "chi-square gate: the share of consistent measurements it accepts; 1 turns it off",
          Range::closed(0.9, 1.0));
  v.field("reset_after_rejections", reset_after_rejections, "this many gate rejections in a row re-anchor the filter at the last one",
          Range::closed(1, 10000));
  v.field("accel_noise_mps2_rthz", accel_noise_mps2_rthz, "process noise: white acceleration on v (m/s^2 per root Hz)",
          Range::openLow(0.0, 100.0));
  v.field("rate_noise_radps_rthz", rate_noise_radps_rthz, "process noise: white body rate on the attitude (rad/s per root Hz)",
          Range::openLow(0.0, 10.0));
  v.field("estimate_bias", estimate_bias, "estimate a specific-force bias in N (IMU bias, thrust scale, drag)");
  v.field("bias_walk_mps3_rthz", bias_walk_mps3_rthz, "white noise driving the bias's rate (m/s^3 per root Hz)",
          Range::openLow(0.0, 10.0));
  v.field("estimate_world_bias", estimate_world_bias,
          "estimate a second bias constant in W (drag in a steady wind), which turns in N at the frame's rate");
  v.field("world_bias_walk_mps3_rthz", world_bias_walk_mps3_rthz, "white noise driving the W-fixed bias's rate (m/s^3 per root Hz)",
          Range::openLow(0.0, 10.0));
  v.field("initial_world_bias_sigma_mps2", initial_world_bias_sigma_mps2, "W-fixed bias sigma at a start",
          Range::openLow(0.0, 10.0));
  v.field("initial_velocity_sigma_mps", initial_velocity_sigma_mps, "velocity sigma at a start from a measurement without velocity",
          Range::openLow(0.0, 100.0));
  v.field("initial_bias_sigma_mps2", initial_bias_sigma_mps2, "bias sigma at a start", Range::openLow(0.0, 10.0));
  v.field("frame_source", frame_source, "Omega for prediction and output: filtered (the frame filter) or raw (the samples)");
  v.field("max_step_s", max_step_s, "longest RK4 step of the prediction", Range::closed(1e-4, 0.05));
  v.field("measurement_timeout_s", measurement_timeout_s, "status predicting when the newest fused measurement is older than this",
          Range::openLow(0.0, 10.0));
  v.field("max_imu_gap_s", max_imu_gap_s, "a longer gap between IMU samples resets the filter", Range::openLow(0.0, 1.0));
  v.field("max_extrapolation_s", max_extrapolation_s,
          "the output is predicted at most this far past the newest IMU sample (more than imu_latency_s and the forward delay)",
          Range::openLow(0.0, 1.0));
  v.field("max_position_sigma_m", max_position_sigma_m, "a larger position sigma counts as diverged: reset",
          Range::openLow(0.0, 1000.0));
  v.field("max_range_m", max_range_m, "a larger |p| counts as diverged: reset; a measurement with one is invalid",
          Range::openLow(0.0, 1e6));
  v.field("max_speed_mps", max_speed_mps, "a larger |v| counts as diverged: reset; a measurement with one is invalid",
          Range::openLow(0.0, 1e4));
  v.field("max_specific_force_mps2", max_specific_force_mps2, "an IMU sample's |f| or a command's thrust beyond is invalid",
          Range::openLow(kGravity_mps2, 1e4));
  v.field("max_rate_radps", max_rate_radps, "an IMU sample's |Omega| or a command's |w| beyond is invalid",
          Range::openLow(0.0, 1e3));
  // About 4 kB a state (its covariance and its prior's): 10000 is 40 MB.
  v.field("imu_history", imu_history, "IMU samples (with their states) kept for roll-back", Range::closed(4, 10000));
  v.field("measurement_history", measurement_history, "measurements kept for re-fusion after a roll-back",
          Range::closed(2, 1000));
  v.field("command_history", command_history, "commands kept", Range::closed(2, 10000));
  v.section("frame", frame, "the frame filter: f, Omega and beta for the output");
}

void EstimatorConfig::validate() const {
  if (frame_source != "filtered" && frame_source != "raw")
    throw InputError("frame_source: unknown source '" + frame_source + "' (known: filtered, raw)");
  requireField(max_extrapolation_s > imu_latency_s, "max_extrapolation_s", "above imu_latency_s", max_extrapolation_s);
}

RelativeStateEstimator::RelativeStateEstimator(const EstimatorConfig& config, double forward_delay_s,
                                               const Eigen::Vector3d& rotor_drag_B_per_s)
    : config_(validated(config, forward_delay_s, rotor_drag_B_per_s)),
      forward_delay_s_(forward_delay_s),
      rotor_drag_B_per_s_(rotor_drag_B_per_s),
      filtered_frame_(config.frame_source == "filtered"),
      drag_(rotor_drag_B_per_s.any()),
      gate_with_velocity_(gateThreshold(9, config.gate_probability)),
      gate_without_velocity_(gateThreshold(6, config.gate_probability)),
      frame_filter_(config.frame),
      nodes_(static_cast<std::size_t>(config.imu_history)),
      node_capacity_(config.imu_history),
      measurements_(static_cast<std::size_t>(config.measurement_history)),
      measurement_capacity_(config.measurement_history),
      commands_(static_cast<std::size_t>(config.command_history)),
      command_capacity_(config.command_history) {
  last_output_ = uninitialisedOutput(0.0);
}

// ---- inputs ---------------------------------------------------------------------------

void RelativeStateEstimator::addImuReceived(double received_s, const mpc::FrameMotion& imu) noexcept {
  addImu(received_s - config_.imu_latency_s, imu);
}

void RelativeStateEstimator::addMeasurementReceived(double received_s, const mpc::RelativeState& measured,
                                                    bool has_velocity) noexcept {
  addMeasurement(received_s - config_.measurement_latency_s, measured, has_velocity);
}

bool RelativeStateEstimator::plausible(const mpc::FrameMotion& imu) const {
  // A NaN fails every comparison, so these reject it too.
  return imu.specific_force_N_mps2.norm() <= config_.max_specific_force_mps2 && imu.rate_N_radps.norm() <= config_.max_rate_radps;
}

void RelativeStateEstimator::addImu(double stamp_s, const mpc::FrameMotion& imu) noexcept {
  if (!std::isfinite(stamp_s) || !plausible(imu)) {
    ++counts_.invalid_inputs;
    return;
  }
  if (node_count_ > 0) {
    const Node& newest = node(node_count_ - 1);
    if (stamp_s <= newest.t_s) {
      ++counts_.out_of_order_imu;
      return;
    }
    if (stamp_s - newest.t_s > config_.max_imu_gap_s) {
      // Predicting across the gap would be a guess: start again from this sample.
      if (newest.valid) reset(ResetReason::kImuGap, stamp_s);
      node_count_ = 0;
      frame_filter_.reset();
    }
  }
  frame_filter_.add(stamp_s, imu);
  ++counts_.imu_samples;
  if (node_count_ == node_capacity_) dropOldestNode();
  Node& n = node(node_count_);
  ++node_count_;
  n.t_s = stamp_s;
  n.raw = imu;
  n.raw.angular_accel_N_radps2.setZero();
  const mpc::FrameMotion filtered = frame_filter_.at(stamp_s);
  n.omega_filtered_N_radps = filtered.rate_N_radps;
  n.beta_filtered_N_radps2 = filtered.angular_accel_N_radps2;
  n.valid = false;
  n.prior_valid = false;
  rebuild(std::max(0, node_count_ - 2));
}

void RelativeStateEstimator::addCommand(double apply_s, const mpc::Command& command) noexcept {
  const mpc::InputVector u = command.toVector();
  if (!std::isfinite(apply_s) || !(std::abs(command.thrust_mps2) <= config_.max_specific_force_mps2) ||
      !(command.rate_B_radps.norm() <= config_.max_rate_radps)) {
    ++counts_.invalid_inputs;
    return;
  }
  int at = command_count_;
  while (at > 0 && storedCommand(at - 1).apply_s > apply_s) --at;
  if (at > 0 && storedCommand(at - 1).apply_s == apply_s) {
    storedCommand(at - 1).u = u;  // a newer command for the same instant replaces it
  } else {
    if (command_count_ == command_capacity_) {  // full: the oldest goes
      if (at == 0) return;  // older than everything kept
      // A segment that saw it would now be predicted without it: no prior stands for that.
      for (int i = 0; i < node_count_; ++i) node(i).prior_valid = false;
      dropOldestCommands(1);
      --at;
    }
    for (int i = command_count_; i > at; --i) storedCommand(i) = storedCommand(i - 1);  // usually none: it comes last
    storedCommand(at) = {apply_s, u};
    ++command_count_;
  }
  // A command that applies inside the propagated history changes it: re-propagate from there.
  if (node_count_ >= 2 && apply_s < node(node_count_ - 1).t_s) rebuild(std::max(0, lastNodeBefore(apply_s)));
}

void RelativeStateEstimator::addMeasurement(double stamp_s, const mpc::RelativeState& measured, bool has_velocity) noexcept {
  const double q_norm = measured.q_NB.norm();
  if (!std::isfinite(stamp_s) || !(measured.p_N_m.norm() <= config_.max_range_m) ||
      (has_velocity && !(measured.v_N_mps.norm() <= config_.max_speed_mps)) || !(std::abs(q_norm - 1.0) <= 0.1)) {
    ++counts_.invalid_inputs;
    return;
  }
  Measurement m{stamp_s, measured, has_velocity, Decision::kUndecided};
  m.z.q_NB.normalize();
  if (!has_velocity) m.z.v_N_mps.setZero();
  if (stamp_s >= newest_raw_s_) {
    newest_raw_s_ = stamp_s;
    newest_raw_ = m.z;
    have_raw_ = true;
  }
  const bool before_history =
      node_count_ > 0 && (stamp_s < node(0).t_s || (stamp_s == node(0).t_s && node(0).valid));
  if (stamp_s <= floor_s_ || before_history) {
    ++counts_.measurements_too_old;
    return;
  }
  int at = measurement_count_;
  while (at > 0 && measurement(at - 1).t_s > stamp_s) --at;
  if (measurement_count_ == measurement_capacity_) {  // full: the oldest goes
    if (at == 0) {
      ++counts_.measurements_too_old;
      return;
    }
    // The prior of the node after it fused it when it fell inside the segment (one stamped at
    // a node is fused after its prior).
    const double oldest = measurement(0).t_s;
    const int after = lastNodeBefore(oldest) + 1;
    if (after > 0 && after < node_count_ && node(after).t_s != oldest) node(after).prior_valid = false;
    dropOldestMeasurements(1);
    --at;
  }
  for (int i = measurement_count_; i > at; --i) measurement(i) = measurement(i - 1);  // usually none: it comes last
  measurement(at) = m;
  ++measurement_count_;
  // Newer than the newest IMU sample: it waits there and is fused when the IMU passes it.
  if (node_count_ == 0 || stamp_s > node(node_count_ - 1).t_s) return;
  // Stamped at a node (IMU and localisation on one clock): what came before it is unchanged,
  // and the roll-back starts from that node's prior.
  const int from = std::max(0, lastNodeBefore(stamp_s));
  rebuild(from, from + 1 < node_count_ && node(from + 1).t_s == stamp_s);
}

// ---- the filter -----------------------------------------------------------------------

int RelativeStateEstimator::lastNodeBefore(double t_s) const {
  int low = 0, high = node_count_;  // the first node with t >= t_s, by bisection
  while (low < high) {
    const int middle = (low + high) / 2;
    (node(middle).t_s < t_s ? low = middle + 1 : high = middle);
  }
  return low - 1;
}

int RelativeStateEstimator::activeCommand(double t_s) const {
  int low = 0, high = command_count_;  // the first command applying after t_s
  while (low < high) {
    const int middle = (low + high) / 2;
    (storedCommand(middle).apply_s <= t_s ? low = middle + 1 : high = middle);
  }
  return low - 1;
}

RelativeStateEstimator::FrameLine RelativeStateEstimator::segmentFrame(int j) const {
  const Node& a = node(j);
  const Node& b = node(j + 1);
  const double dt = b.t_s - a.t_s;
  FrameLine line;
  line.t0_s = a.t_s;
  line.f0 = a.raw.specific_force_N_mps2;
  line.f_slope = (b.raw.specific_force_N_mps2 - a.raw.specific_force_N_mps2) / dt;
  if (filtered_frame_) {
    line.omega0 = a.omega_filtered_N_radps;
    line.beta = a.beta_filtered_N_radps2;
  } else {
    line.omega0 = a.raw.rate_N_radps;
    line.beta = (b.raw.rate_N_radps - a.raw.rate_N_radps) / dt;
  }
  return line;
}

RelativeStateEstimator::FrameLine RelativeStateEstimator::extrapolationFrame() const {
  const Node& n = node(node_count_ - 1);
  FrameLine line;
  line.t0_s = n.t_s;
  line.f0 = filtered_frame_ ? frame_filter_.at(n.t_s).specific_force_N_mps2 : n.raw.specific_force_N_mps2;
  line.f_slope.setZero();
  line.omega0 = filtered_frame_ ? n.omega_filtered_N_radps : n.raw.rate_N_radps;
  line.beta = n.beta_filtered_N_radps2;
  return line;
}

void RelativeStateEstimator::predict(FilterState& s, const ErrorMatrix& P_from, ErrorMatrix& P, double t_from, double t_to,
                                     const FrameLine& line) const {
  const ErrorMatrix* source = &P_from;  // P after the first step
  const double qa2 = config_.accel_noise_mps2_rthz * config_.accel_noise_mps2_rthz;
  const double qw2 = config_.rate_noise_radps_rthz * config_.rate_noise_radps_rthz;
  const double qb2 = config_.estimate_bias ? config_.bias_walk_mps3_rthz * config_.bias_walk_mps3_rthz : 0.0;
  const double qbw2 =
      config_.estimate_world_bias ? config_.world_bias_walk_mps3_rthz * config_.world_bias_walk_mps3_rthz : 0.0;
  double t = t_from;
  while (t_to - t > kTinyStep_s) {
    // Sub-steps end where a command takes effect, so that each holds one command.
    const int c = activeCommand(t);
    double next = std::min(t_to, t + config_.max_step_s);
    if (c + 1 < command_count_) next = std::min(next, storedCommand(c + 1).apply_s);
    const double h = next - t;
    if (h > kTinyStep_s) {
      const mpc::InputVector u = c >= 0 ? storedCommand(c).u : mpc::Command{}.toVector();  // hover before any
      mpc::FrameMotion frame;
      frame.specific_force_N_mps2 = line.f0 + line.f_slope * (t + 0.5 * h - line.t0_s);  // exact mean of a linear f
      frame.rate_N_radps = line.omega0 + line.beta * (t - line.t0_s);
      frame.angular_accel_N_radps2 = line.beta;
      if (drag_) frame.drag_N_per_s = mpc::rotorDragInN(fromWxyz(s.x.segment<4>(6)), rotor_drag_B_per_s_);
      ErrorMatrix Phi;
      s = predictStep(s, u, frame, h, &Phi);
      propagateCovariance(Phi, *source, P);
      source = &P;
      // White acceleration integrated exactly into p and v; white rate into dtheta; the bias walk.
      P.block<3, 3>(0, 0).diagonal().array() += qa2 * h * h * h / 3.0;
      P.block<3, 3>(0, 3).diagonal().array() += qa2 * h * h / 2.0;
      P.block<3, 3>(3, 0).diagonal().array() += qa2 * h * h / 2.0;
      P.block<3, 3>(3, 3).diagonal().array() += qa2 * h;
      P.block<3, 3>(6, 6).diagonal().array() += qw2 * h;
      P.block<3, 3>(9, 9).diagonal().array() += qb2 * h;
      P.block<3, 3>(12, 12).diagonal().array() += qbw2 * h;  // a walk in W: isotropic, the same in N
      // P stays exactly symmetric: propagateCovariance mirrors its lower triangle, and the
      // noise adds the same to both off-diagonal blocks.
    }
    t = next;
  }
  if (source != &P) copyCovariance(*source, P);  // no step taken
}

void RelativeStateEstimator::anchor(const Measurement& m, FilterState& s, ErrorMatrix& P) const {
  s.x = m.z.toVector();
  s.bias_N_mps2.setZero();
  s.world_bias_N_mps2.setZero();
  ErrorVector variance;
  const double v_sigma = m.has_velocity ? config_.velocity_sigma_mps : config_.initial_velocity_sigma_mps;
  const double b_sigma = config_.estimate_bias ? config_.initial_bias_sigma_mps2 : 0.0;
  const double bw_sigma = config_.estimate_world_bias ? config_.initial_world_bias_sigma_mps2 : 0.0;
  variance << Eigen::Vector3d::Constant(config_.position_sigma_m * config_.position_sigma_m),
      Eigen::Vector3d::Constant(v_sigma * v_sigma),
      Eigen::Vector3d::Constant(config_.attitude_sigma_rad * config_.attitude_sigma_rad),
      Eigen::Vector3d::Constant(b_sigma * b_sigma), Eigen::Vector3d::Constant(bw_sigma * bw_sigma);
  P = variance.asDiagonal();
}

bool RelativeStateEstimator::update(const Measurement& m, FilterState& s, ErrorMatrix& P, bool gate) const {
  const mpc::RelativeState estimate = mpc::RelativeState::fromVector(s.x);
  const Eigen::Vector3d attitude = rotationVectorFromQuaternion(estimate.q_NB.conjugate() * m.z.q_NB);
  const double p2 = config_.position_sigma_m * config_.position_sigma_m;
  const double a2 = config_.attitude_sigma_rad * config_.attitude_sigma_rad;
  if (m.has_velocity) {
    Eigen::Matrix<double, 9, 1> y, r2;
    y << m.z.p_N_m - estimate.p_N_m, m.z.v_N_mps - estimate.v_N_mps, attitude;
    const double v2 = config_.velocity_sigma_mps * config_.velocity_sigma_mps;
    r2 << p2, p2, p2, v2, v2, v2, a2, a2, a2;
    return kalmanUpdate(s, P, true, y, r2, gate ? gate_with_velocity_ : std::numeric_limits<double>::infinity());
  }
  Eigen::Matrix<double, 9, 1> y, r2;
  y << m.z.p_N_m - estimate.p_N_m, attitude, Eigen::Vector3d::Zero();  // the last three unused
  r2 << p2, p2, p2, a2, a2, a2, 0.0, 0.0, 0.0;
  return kalmanUpdate(s, P, false, y, r2, gate ? gate_without_velocity_ : std::numeric_limits<double>::infinity());
}

void RelativeStateEstimator::fuse(Measurement& m, FilterState& s, ErrorMatrix& P, bool& valid) {
  const bool first_time = m.decision == Decision::kUndecided;
  if (m.decision == Decision::kRejected) return;
  if (!valid) {  // the first measurement after a start or a reset: the filter starts at it
    anchor(m, s, P);
    valid = true;
    if (first_time) {
      m.decision = Decision::kAccepted;
      ++counts_.measurements_accepted;
      rejection_streak_ = 0;
      newest_fused_s_ = std::max(newest_fused_s_, m.t_s);
    }
    return;
  }
  if (m.decision == Decision::kReanchor) {
    anchor(m, s, P);
    return;
  }
  if (m.decision == Decision::kAccepted) {
    update(m, s, P, false);
    return;
  }
  if (update(m, s, P, true)) {
    m.decision = Decision::kAccepted;
    ++counts_.measurements_accepted;
    rejection_streak_ = 0;
    newest_fused_s_ = std::max(newest_fused_s_, m.t_s);
    return;
  }
  ++counts_.measurements_rejected;
  m.decision = Decision::kRejected;
  if (++rejection_streak_ >= config_.reset_after_rejections) {
    // Every recent measurement disagrees: the filter, not the sensor, is likely wrong.
    m.decision = Decision::kReanchor;
    anchor(m, s, P);
    rejection_streak_ = 0;
    newest_fused_s_ = std::max(newest_fused_s_, m.t_s);
    floor_s_ = std::max(floor_s_, m.t_s);
    ++counts_.resets;
    counts_.last_reset = ResetReason::kRejectionStreak;
    counts_.last_reset_s = m.t_s;
  }
}

bool RelativeStateEstimator::sane(const FilterState& s, const ErrorMatrix& P) const {
  const double max_variance = config_.max_position_sigma_m * config_.max_position_sigma_m;
  return finiteFilter(s, P) && s.x.segment<3>(0).norm() <= config_.max_range_m &&
         s.x.segment<3>(3).norm() <= config_.max_speed_mps && P.diagonal().head<3>().maxCoeff() <= max_variance &&
         P.diagonal().minCoeff() >= -1e-12;
}

void RelativeStateEstimator::rebuild(int from, bool from_prior) {
  // The state is carried in s; the covariance is written straight into the nodes' own
  // (a segment's prediction into the next node's prior, what is fused at the node into its
  // posterior): one copy a node, from its prior to its posterior, where a working copy
  // would take three. A covariance of an invalid filter is never read (anchor writes all of
  // it), nor a node's after a reset.
  Node& start = node(from);
  FilterState s = start.state;
  bool valid = start.valid;
  from_prior = from_prior && valid;  // a start made below changes what the prior came from
  double t = start.t_s;
  // The measurements to fuse: those stamped after the start (and at it, while not yet started).
  // Sorted by stamp, so the first of them is found from the newest end, where it usually is.
  int mi = measurement_count_;
  while (mi > 0 && (valid ? measurement(mi - 1).t_s > t : measurement(mi - 1).t_s >= t)) --mi;
  if (!valid) {
    for (; mi < measurement_count_ && measurement(mi).t_s == t; ++mi) fuse(measurement(mi), s, start.P, valid);
    if (valid) {
      start.state = s;
      start.valid = true;
    }
  }
  const ErrorMatrix* current = &start.P;  // the covariance of s
  for (int j = from; j + 1 < node_count_; ++j) {
    Node& next = node(j + 1);
    const FrameLine line = segmentFrame(j);
    if (j == from && from_prior && next.prior_valid) {
      s = next.prior_state;
      valid = true;
      while (mi < measurement_count_ && measurement(mi).t_s < next.t_s) ++mi;  // fused into the prior
    } else {
      for (; mi < measurement_count_ && measurement(mi).t_s < next.t_s; ++mi) {
        Measurement& m = measurement(mi);
        if (valid) {
          predict(s, *current, next.prior_P, t, m.t_s, line);
          current = &next.prior_P;
        }
        t = m.t_s;
        fuse(m, s, next.prior_P, valid);  // an update in place, or an anchor that writes it all
        if (valid) current = &next.prior_P;
      }
      if (valid) predict(s, *current, next.prior_P, t, next.t_s, line);
      next.prior_state = s;
      next.prior_valid = valid;
    }
    if (valid) copyCovariance(next.prior_P, next.P);
    t = next.t_s;
    for (; mi < measurement_count_ && measurement(mi).t_s == next.t_s; ++mi) fuse(measurement(mi), s, next.P, valid);
    if (valid) {
      const double dt = next.t_s - line.t0_s;
      // At the node the frame filter's Omega may jump (its correction): v follows.
      if (filtered_frame_) estimation::followRateJump(s, next.P, next.omega_filtered_N_radps - (line.omega0 + line.beta * dt));
      if (!sane(s, next.P)) {
        const bool finite_state = finiteFilter(s, next.P);
        reset(finite_state ? ResetReason::kDiverged : ResetReason::kNonFinite, next.t_s);
        return;
      }
    }
    t = next.t_s;
    next.state = s;
    next.valid = valid;
    current = &next.P;
  }
}

void RelativeStateEstimator::reset(ResetReason reason, double t_s) {
  ++counts_.resets;
  counts_.last_reset = reason;
  counts_.last_reset_s = t_s;
  for (int i = 0; i < node_count_; ++i) node(i).valid = node(i).prior_valid = false;
  floor_s_ = std::max(floor_s_, t_s);
  int drop = 0;
  while (drop < measurement_count_ && measurement(drop).t_s <= t_s) ++drop;
  dropOldestMeasurements(drop);
  rejection_streak_ = 0;
  // The IMU stream may be what went wrong: the frame filter starts again from the newest sample.
  if ((reason == ResetReason::kDiverged || reason == ResetReason::kNonFinite) && node_count_ > 0) {
    frame_filter_.reset();
    frame_filter_.add(node(node_count_ - 1).t_s, node(node_count_ - 1).raw);
  }
}

void RelativeStateEstimator::dropOldestMeasurements(int count) {
  measurement_start_ = ringIndex(measurement_start_, count, measurement_capacity_);
  measurement_count_ -= count;
}

void RelativeStateEstimator::dropOldestCommands(int count) {
  command_start_ = ringIndex(command_start_, count, command_capacity_);
  command_count_ -= count;
}

void RelativeStateEstimator::dropOldestNode() {
  node_start_ = ringIndex(node_start_, 1, node_capacity_);
  --node_count_;
  const double oldest = node(0).t_s;
  // No roll-back reaches before the oldest node: what is older can never be fused again.
  int drop = 0;
  while (drop < measurement_count_ && measurement(drop).t_s < oldest) ++drop;
  dropOldestMeasurements(drop);
  const int active = activeCommand(oldest);  // the command in force at the oldest node stays
  if (active > 0) dropOldestCommands(active);
}

// ---- the output -----------------------------------------------------------------------

EstimatorOutput RelativeStateEstimator::uninitialisedOutput(double t_s) const {
  EstimatorOutput out;
  out.status = EstimatorStatus::kUninitialised;
  out.t_s = t_s;
  if (have_raw_) out.state = newest_raw_;
  if (frame_filter_.ready()) out.frame = frame_filter_.at(t_s);
  out.counts = counts_;
  return out;
}

EstimatorOutput RelativeStateEstimator::estimate(double t_s) noexcept {
  if (!std::isfinite(t_s)) {
    ++counts_.invalid_inputs;
    last_output_.counts = counts_;
    return last_output_;
  }
  const double t_out = t_s + forward_delay_s_;
  if (node_count_ == 0 || !node(node_count_ - 1).valid) {
    last_output_ = uninitialisedOutput(t_out);
    return last_output_;
  }
  const Node& newest = node(node_count_ - 1);
  FilterState s;
  // The output's covariance: a node's own, or predicted from it. Over no more than a rounding
  // error predict() would take no step (the usual case: the newest sample is stamped at the
  // time asked plus the forward delay), so neither the node's covariance is copied nor the
  // frame for the step made.
  const ErrorMatrix* P = nullptr;
  ErrorMatrix predicted;
  double t_end = t_out;
  bool stale = false;
  if (t_out >= newest.t_s) {
    stale = t_out - newest.t_s > config_.max_extrapolation_s;
    if (stale) t_end = newest.t_s + config_.max_extrapolation_s;
    s = newest.state;
    P = &newest.P;
    if (t_end - newest.t_s > kTinyStep_s) {
      predict(s, newest.P, predicted, newest.t_s, t_end, extrapolationFrame());
      P = &predicted;
    }
  } else {
    // Before the newest sample (an IMU stamped ahead of the clock): predicted from the node
    // before, without re-fusing a measurement inside that one interval.
    int k = lastNodeBefore(t_out);
    while (k >= 0 && !node(k).valid) --k;
    if (k < 0) {
      k = 0;
      while (!node(k).valid) ++k;
      t_end = node(k).t_s;
    }
    s = node(k).state;
    P = &node(k).P;
    if (k + 1 < node_count_ && t_end - node(k).t_s > kTinyStep_s) {
      predict(s, node(k).P, predicted, node(k).t_s, t_end, segmentFrame(k));
      P = &predicted;
    }
  }
  if (!sane(s, *P)) {
    const bool finite_state = finiteFilter(s, *P);
    reset(finite_state ? ResetReason::kDiverged : ResetReason::kNonFinite, newest.t_s);
    last_output_ = uninitialisedOutput(t_out);
    return last_output_;
  }
  EstimatorOutput out;
  out.t_s = t_end;
  out.state = mpc::RelativeState::fromVector(s.x);
  out.specific_force_bias_N_mps2 = s.totalBias();
  out.world_bias_N_mps2 = s.world_bias_N_mps2;
  out.covariance_diagonal = P->diagonal();
  const double ahead = t_end - newest.t_s;
  out.frame.angular_accel_N_radps2 = newest.beta_filtered_N_radps2;
  out.frame.rate_N_radps = (filtered_frame_ ? newest.omega_filtered_N_radps : newest.raw.rate_N_radps) +
                           ahead * newest.beta_filtered_N_radps2;
  out.frame.specific_force_N_mps2 =
      (filtered_frame_ ? frame_filter_.at(newest.t_s).specific_force_N_mps2 : newest.raw.specific_force_N_mps2) - s.totalBias();
  out.since_measurement_s = t_end - newest_fused_s_;
  out.status = stale ? EstimatorStatus::kImuStale
                     : (out.since_measurement_s > config_.measurement_timeout_s ? EstimatorStatus::kPredicting
                                                                                : EstimatorStatus::kTracking);
  out.counts = counts_;
  const bool finite_output = std::isfinite(out.t_s) && out.state.toVector().allFinite() && out.frame.rate_N_radps.allFinite() &&
                             out.frame.specific_force_N_mps2.allFinite() && out.frame.angular_accel_N_radps2.allFinite() &&
                             out.covariance_diagonal.allFinite() && std::isfinite(out.since_measurement_s);
  if (!finite_output) {  // a guarantee, not an expected path: sane() above checks the state
    reset(ResetReason::kNonFinite, newest.t_s);
    last_output_ = uninitialisedOutput(t_out);
    return last_output_;
  }
  last_output_ = out;
  return out;
}

}  // namespace coni::estimation
