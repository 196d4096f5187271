// The relative-state estimator before its covariance products used the transition's
// structure: estimation/src/relative_state_estimator.cpp and predictStep of error_state.cpp
// as they were, verbatim (tests/reference/plain_estimator.hpp), and the update and the rate
// jump as free functions for the kernels' tests.
#include "plain_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "coni/common/rotation.hpp"

namespace coni::estimation::plain {

FilterState predictStep(const FilterState& state, const mpc::InputVector& u, const mpc::FrameMotion& frame, double h_s,
                        ErrorMatrix* Phi) {
  // b_W turns with W as seen from N: over the step, the rotation by -Omega h (Omega at mid-step).
  const Eigen::Vector3d omega_mid = frame.rate_N_radps + 0.5 * h_s * frame.angular_accel_N_radps2;
  const Eigen::Matrix3d turn = quaternionFromRotationVector(-h_s * omega_mid).toRotationMatrix();
  const Eigen::Matrix3d half_turn = quaternionFromRotationVector(-0.5 * h_s * omega_mid).toRotationMatrix();
  mpc::FrameMotion biased = frame;
  biased.specific_force_N_mps2 -= state.bias_N_mps2 + half_turn * state.world_bias_N_mps2;  // v_dot = ... - (f_measured - b)
  mpc::StateJacobian A;
  FilterState next = state;
  next.x = mpc::discreteStep(state.x, u, biased, h_s, 1, Phi ? &A : nullptr, nullptr);
  const double q_norm = next.x.segment<4>(6).norm();
  next.x.segment<4>(6) /= q_norm;
  next.world_bias_N_mps2 = turn * state.world_bias_N_mps2;
  if (Phi) {
    // e -> x: q = q_hat (x) (1, dtheta / 2); x' -> e': dtheta' = 2 vec(q_hat'^* (x) q' / |q'|).
    Eigen::Matrix<double, mpc::kStateSize, 9> in = Eigen::Matrix<double, mpc::kStateSize, 9>::Zero();
    in.topLeftCorner<6, 6>().setIdentity();
    in.block<4, 3>(6, 6) = 0.5 * quaternionLeftMatrix(state.x.segment<4>(6)).rightCols<3>();
    Eigen::Matrix<double, 9, mpc::kStateSize> out = Eigen::Matrix<double, 9, mpc::kStateSize>::Zero();
    out.topLeftCorner<6, 6>().setIdentity();
    const Eigen::Vector4d q = next.x.segment<4>(6);
    out.block<3, 4>(6, 6) = (2.0 / q_norm) * quaternionLeftMatrix(Eigen::Vector4d(q(0), -q(1), -q(2), -q(3))).bottomRows<3>();
    const Eigen::Matrix<double, 9, 9> M = out * A * in;
    Phi->setZero();
    Phi->topLeftCorner<9, 9>() = M;
    // The bias acts as a constant acceleration: int_0^h Phi(h, s) E_v ds by the trapezoid rule.
    Phi->block<9, 3>(0, 9) = 0.5 * h_s * M.middleCols<3>(3);
    Phi->block<3, 3>(3, 9) += 0.5 * h_s * Eigen::Matrix3d::Identity();
    Phi->block<3, 3>(9, 9).setIdentity();
    // b_W the same, by the trapezoid rule on its turned value: at the start and the end.
    Phi->block<9, 3>(0, 12) = 0.5 * h_s * M.middleCols<3>(3);
    Phi->block<3, 3>(3, 12) += 0.5 * h_s * turn;
    Phi->block<3, 3>(12, 12) = turn;
  }
  return next;
}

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

double gateThreshold(int dof, double probability) {
  return probability >= 1.0 ? std::numeric_limits<double>::infinity() : chiSquareQuantile(dof, probability);
}

// One Kalman update of the error state with M measured components (H selects them).
template <int M>
bool kalmanUpdate(FilterState& s, ErrorMatrix& P, const Eigen::Matrix<double, M, kErrorSize>& H,
                  const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, 1>& r2, double gate) {
  using Square = Eigen::Matrix<double, M, M>;
  const Eigen::Matrix<double, kErrorSize, M> PHt = P * H.transpose();
  Square S = H * PHt;
  S.diagonal() += r2;
  const Eigen::LLT<Square> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const double d2 = y.dot(llt.solve(y));  // the innovation's squared Mahalanobis length
  if (!(d2 <= gate)) return false;
  const Eigen::Matrix<double, kErrorSize, M> K = llt.solve(PHt.transpose()).transpose();
  const ErrorVector e = K * y;
  // Joseph form: stays symmetric positive semi-definite under round-off.
  const ErrorMatrix IKH = ErrorMatrix::Identity() - K * H;
  P = IKH * P * IKH.transpose() + K * r2.asDiagonal() * K.transpose();
  // The error is now about the corrected attitude: e' = G e, G = I - [dtheta / 2]x on its block.
  ErrorMatrix G = ErrorMatrix::Identity();
  G.block<3, 3>(6, 6) -= 0.5 * skew(e.segment<3>(6));
  P = G * P * G.transpose();
  P = 0.5 * (P + P.transpose()).eval();
  s = inject(s, e);
  return true;
}

// Every value of the filter finite (its state, both biases, the covariance).
bool finiteState(const FilterState& s, const ErrorMatrix& P) {
  return s.x.allFinite() && s.bias_N_mps2.allFinite() && s.world_bias_N_mps2.allFinite() && P.allFinite();
}

}  // namespace

bool kalmanUpdate(FilterState& s, ErrorMatrix& P, bool with_velocity, const Eigen::Matrix<double, 9, 1>& y,
                  const Eigen::Matrix<double, 9, 1>& r2, double gate) {
  if (with_velocity) {
    Eigen::Matrix<double, 9, kErrorSize> H = Eigen::Matrix<double, 9, kErrorSize>::Zero();
    H.leftCols<9>().setIdentity();
    return kalmanUpdate<9>(s, P, H, y, r2, gate);
  }
  Eigen::Matrix<double, 6, kErrorSize> H = Eigen::Matrix<double, 6, kErrorSize>::Zero();
  H.block<3, 3>(0, 0).setIdentity();
  H.block<3, 3>(3, 6).setIdentity();
  return kalmanUpdate<6>(s, P, H, y.head<6>(), r2.head<6>(), gate);
}

void followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump) {
  const Eigen::Vector3d p = s.x.segment<3>(0);
  s.x.segment<3>(3) -= jump.cross(p);
  ErrorMatrix J = ErrorMatrix::Identity();
  J.block<3, 3>(3, 0) = -skew(jump);
  P = J * P * J.transpose();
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
      measurements_(static_cast<std::size_t>(config.measurement_history)),
      commands_(static_cast<std::size_t>(config.command_history)) {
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
  if (node_count_ == static_cast<int>(nodes_.size())) dropOldestNode();
  Node& n = node(node_count_);
  ++node_count_;
  n.t_s = stamp_s;
  n.raw = imu;
  n.raw.angular_accel_N_radps2.setZero();
  const mpc::FrameMotion filtered = frame_filter_.at(stamp_s);
  n.omega_filtered_N_radps = filtered.rate_N_radps;
  n.beta_filtered_N_radps2 = filtered.angular_accel_N_radps2;
  n.valid = false;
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
  while (at > 0 && commands_[at - 1].apply_s > apply_s) --at;
  if (at > 0 && commands_[at - 1].apply_s == apply_s) {
    commands_[at - 1].u = u;  // a newer command for the same instant replaces it
  } else {
    if (command_count_ == static_cast<int>(commands_.size())) {  // full: the oldest goes
      if (at == 0) return;  // older than everything kept
      std::move(commands_.begin() + 1, commands_.begin() + command_count_, commands_.begin());
      --command_count_;
      --at;
    }
    std::move_backward(commands_.begin() + at, commands_.begin() + command_count_, commands_.begin() + command_count_ + 1);
    commands_[at] = {apply_s, u};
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
  while (at > 0 && measurements_[at - 1].t_s > stamp_s) --at;
  if (measurement_count_ == static_cast<int>(measurements_.size())) {  // full: the oldest goes
    if (at == 0) {
      ++counts_.measurements_too_old;
      return;
    }
    std::move(measurements_.begin() + 1, measurements_.begin() + measurement_count_, measurements_.begin());
    --measurement_count_;
    --at;
  }
  std::move_backward(measurements_.begin() + at, measurements_.begin() + measurement_count_,
                     measurements_.begin() + measurement_count_ + 1);
  measurements_[at] = m;
  ++measurement_count_;
  // Newer than the newest IMU sample: it waits there and is fused when the IMU passes it.
  if (node_count_ == 0 || stamp_s > node(node_count_ - 1).t_s) return;
  rebuild(std::max(0, lastNodeBefore(stamp_s)));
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
    (commands_[middle].apply_s <= t_s ? low = middle + 1 : high = middle);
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

void RelativeStateEstimator::predict(FilterState& s, ErrorMatrix& P, double t_from, double t_to,
                                     const FrameLine& line) const {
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
    if (c + 1 < command_count_) next = std::min(next, commands_[c + 1].apply_s);
    const double h = next - t;
    if (h > kTinyStep_s) {
      const mpc::InputVector u = c >= 0 ? commands_[c].u : mpc::Command{}.toVector();  // hover before any
      mpc::FrameMotion frame;
      frame.specific_force_N_mps2 = line.f0 + line.f_slope * (t + 0.5 * h - line.t0_s);  // exact mean of a linear f
      frame.rate_N_radps = line.omega0 + line.beta * (t - line.t0_s);
      frame.angular_accel_N_radps2 = line.beta;
      if (drag_) frame.drag_N_per_s = mpc::rotorDragInN(fromWxyz(s.x.segment<4>(6)), rotor_drag_B_per_s_);
      ErrorMatrix Phi;
      s = plain::predictStep(s, u, frame, h, &Phi);
      P = Phi * P * Phi.transpose();
      // White acceleration integrated exactly into p and v; white rate into dtheta; the bias walk.
      P.block<3, 3>(0, 0).diagonal().array() += qa2 * h * h * h / 3.0;
      P.block<3, 3>(0, 3).diagonal().array() += qa2 * h * h / 2.0;
      P.block<3, 3>(3, 0).diagonal().array() += qa2 * h * h / 2.0;
      P.block<3, 3>(3, 3).diagonal().array() += qa2 * h;
      P.block<3, 3>(6, 6).diagonal().array() += qw2 * h;
      P.block<3, 3>(9, 9).diagonal().array() += qb2 * h;
      P.block<3, 3>(12, 12).diagonal().array() += qbw2 * h;  // a walk in W: isotropic, the same in N
      P = 0.5 * (P + P.transpose()).eval();
    }
    t = next;
  }
}

void RelativeStateEstimator::followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump) const {
  // v = R_NW (tdot_B - tdot_N) - Omega x p: a step in Omega is a step -jump x p in v.
  const Eigen::Vector3d p = s.x.segment<3>(0);
  s.x.segment<3>(3) -= jump.cross(p);
  ErrorMatrix J = ErrorMatrix::Identity();
  J.block<3, 3>(3, 0) = -skew(jump);
  P = J * P * J.transpose();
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
    Eigen::Matrix<double, 9, kErrorSize> H = Eigen::Matrix<double, 9, kErrorSize>::Zero();
    H.leftCols<9>().setIdentity();
    Eigen::Matrix<double, 9, 1> y, r2;
    y << m.z.p_N_m - estimate.p_N_m, m.z.v_N_mps - estimate.v_N_mps, attitude;
    const double v2 = config_.velocity_sigma_mps * config_.velocity_sigma_mps;
    r2 << p2, p2, p2, v2, v2, v2, a2, a2, a2;
    return kalmanUpdate<9>(s, P, H, y, r2, gate ? gate_with_velocity_ : std::numeric_limits<double>::infinity());
  }
  Eigen::Matrix<double, 6, kErrorSize> H = Eigen::Matrix<double, 6, kErrorSize>::Zero();
  H.block<3, 3>(0, 0).setIdentity();
  H.block<3, 3>(3, 6).setIdentity();
  Eigen::Matrix<double, 6, 1> y, r2;
  y << m.z.p_N_m - estimate.p_N_m, attitude;
  r2 << p2, p2, p2, a2, a2, a2;
  return kalmanUpdate<6>(s, P, H, y, r2, gate ? gate_without_velocity_ : std::numeric_limits<double>::infinity());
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
  return finiteState(s, P) && s.x.segment<3>(0).norm() <= config_.max_range_m &&
         s.x.segment<3>(3).norm() <= config_.max_speed_mps && P.diagonal().head<3>().maxCoeff() <= max_variance &&
         P.diagonal().minCoeff() >= -1e-12;
}

void RelativeStateEstimator::rebuild(int from) {
  Node& start = node(from);
  FilterState s = start.state;
  ErrorMatrix P = start.P;
  bool valid = start.valid;
  double t = start.t_s;
  // The measurements to fuse: those stamped after the start (and at it, while not yet started).
  int mi = 0;
  while (mi < measurement_count_ && (valid ? measurements_[mi].t_s <= t : measurements_[mi].t_s < t)) ++mi;
  if (!valid) {
    for (; mi < measurement_count_ && measurements_[mi].t_s == t; ++mi) fuse(measurements_[mi], s, P, valid);
    if (valid) {
      start.state = s;
      start.P = P;
      start.valid = true;
    }
  }
  for (int j = from; j + 1 < node_count_; ++j) {
    Node& next = node(j + 1);
    const FrameLine line = segmentFrame(j);
    for (; mi < measurement_count_ && measurements_[mi].t_s <= next.t_s; ++mi) {
      Measurement& m = measurements_[mi];
      if (valid) predict(s, P, t, m.t_s, line);
      t = m.t_s;
      fuse(m, s, P, valid);
    }
    if (valid) {
      predict(s, P, t, next.t_s, line);
      const double dt = next.t_s - line.t0_s;
      if (filtered_frame_) followRateJump(s, P, next.omega_filtered_N_radps - (line.omega0 + line.beta * dt));
      if (!sane(s, P)) {
        const bool finite_state = finiteState(s, P);
        reset(finite_state ? ResetReason::kDiverged : ResetReason::kNonFinite, next.t_s);
        return;
      }
    }
    t = next.t_s;
    next.state = s;
    next.P = P;
    next.valid = valid;
  }
}

void RelativeStateEstimator::reset(ResetReason reason, double t_s) {
  ++counts_.resets;
  counts_.last_reset = reason;
  counts_.last_reset_s = t_s;
  for (int i = 0; i < node_count_; ++i) node(i).valid = false;
  floor_s_ = std::max(floor_s_, t_s);
  int keep = 0;
  while (keep < measurement_count_ && measurements_[keep].t_s <= t_s) ++keep;
  std::move(measurements_.begin() + keep, measurements_.begin() + measurement_count_, measurements_.begin());
  measurement_count_ -= keep;
  rejection_streak_ = 0;
  // The IMU stream may be what went wrong: the frame filter starts again from the newest sample.
  if ((reason == ResetReason::kDiverged || reason == ResetReason::kNonFinite) && node_count_ > 0) {
    frame_filter_.reset();
    frame_filter_.add(node(node_count_ - 1).t_s, node(node_count_ - 1).raw);
  }
}

void RelativeStateEstimator::dropOldestNode() {
  node_start_ = (node_start_ + 1) % static_cast<int>(nodes_.size());
  --node_count_;
  const double oldest = node(0).t_s;
  // No roll-back reaches before the oldest node: what is older can never be fused again.
  int drop = 0;
  while (drop < measurement_count_ && measurements_[drop].t_s < oldest) ++drop;
  std::move(measurements_.begin() + drop, measurements_.begin() + measurement_count_, measurements_.begin());
  measurement_count_ -= drop;
  const int active = activeCommand(oldest);  // the command in force at the oldest node stays
  if (active > 0) {
    std::move(commands_.begin() + active, commands_.begin() + command_count_, commands_.begin());
    command_count_ -= active;
  }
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
  ErrorMatrix P;
  double t_end = t_out;
  bool stale = false;
  if (t_out >= newest.t_s) {
    stale = t_out - newest.t_s > config_.max_extrapolation_s;
    if (stale) t_end = newest.t_s + config_.max_extrapolation_s;
    s = newest.state;
    P = newest.P;
    predict(s, P, newest.t_s, t_end, extrapolationFrame());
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
    P = node(k).P;
    if (k + 1 < node_count_) predict(s, P, node(k).t_s, t_end, segmentFrame(k));
  }
  if (!sane(s, P)) {
    const bool finite_state = finiteState(s, P);
    reset(finite_state ? ResetReason::kDiverged : ResetReason::kNonFinite, newest.t_s);
    last_output_ = uninitialisedOutput(t_out);
    return last_output_;
  }
  EstimatorOutput out;
  out.t_s = t_end;
  out.state = mpc::RelativeState::fromVector(s.x);
  out.specific_force_bias_N_mps2 = s.totalBias();
  out.world_bias_N_mps2 = s.world_bias_N_mps2;
  out.covariance_diagonal = P.diagonal();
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

}  // namespace coni::estimation::plain
