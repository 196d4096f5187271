#include "coni/mpc/ocp.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "coni/common/rotation.hpp"
#include "small_kernels.hpp"

namespace coni::mpc {
void Plan::resize(int horizon) {
  x.assign(horizon + 1, StateVector::Zero());
  u.assign(horizon, InputVector::Zero());
}

namespace {

using namespace kernels;

// r(x) and the attitude rows' Jacobian d(r_6..8)/dq (the rest of J is constant: identity on
// p and v). q_ref^-1 (x) q is written out: left(q_ref^-1) q without the 4 x 4 matrix.
CONI_INLINE void residualAndAttitudeJacobian(const StateVector& x, const StageReference& reference, ResidualVector& r,
                                 Eigen::Matrix<double, 3, 4>* Jq) {
  const Eigen::Quaterniond& ref = reference.q_NB;
  const double c0 = ref.w(), c1 = -ref.x(), c2 = -ref.y(), c3 = -ref.z();  // q_ref^-1, w x y z
  const double q0 = x(6), q1 = x(7), q2 = x(8), q3 = x(9);
  const double e0 = c0 * q0 - c1 * q1 - c2 * q2 - c3 * q3;
  const double e1 = c1 * q0 + c0 * q1 - c3 * q2 + c2 * q3;
  const double e2 = c2 * q0 + c3 * q1 + c0 * q2 - c1 * q3;
  const double e3 = c3 * q0 - c2 * q1 + c1 * q2 + c0 * q3;
  const double scale = e0 < 0.0 ? -2.0 : 2.0;  // the shorter way round: q and -q are one attitude
  for (int i = 0; i < 3; ++i) {
    r(i) = x(i) - reference.p_N_m(i);
    r(3 + i) = x(3 + i) - reference.v_N_mps(i);
  }
  r(6) = scale * e1, r(7) = scale * e2, r(8) = scale * e3;
  if (Jq) {
    // The bottom rows of left(q_ref^-1), times 2 sign.
    *Jq << scale * c1, scale * c0, -scale * c3, scale * c2,
           scale * c2, scale * c3, scale * c0, -scale * c1,
           scale * c3, -scale * c2, scale * c1, scale * c0;
  }
}

// One node's state cost in the QP: Gauss-Newton's Hessian 2 J'WJ and gradient 2 J'W r, from
// J's structure (identity on p and v, Jq on q): Q is block diagonal, its q block J_q' W_q J_q
// formed as one triangle and mirrored (exactly symmetric).
template <bool kAvx>
CONI_INLINE void stateCostBody(const StateVector& x, const StageReference& reference, const ResidualVector& weights,
                               StateMatrix& Q, StateVector& q) {
  ResidualVector r;
  Eigen::Matrix<double, 3, 4> Jq;
  residualAndAttitudeJacobian(x, reference, r, &Jq);
  double w[9];
  for (int i = 0; i < 9; ++i) w[i] = 2.0 * weights(i);
  double* out = Q.data();
  const v4 zero4 = broadcast(0.0);
#pragma GCC unroll 25
  for (int i = 0; i < kStateSize * kStateSize; i += 4) store(out + i, zero4);  // vector stores, not a memset loop
  for (int i = 0; i < 6; ++i) out[i * (kStateSize + 1)] = w[i];
  if constexpr (kAvx) {
    // Column j of the block four-wide: lanes i >= j are the triangle's entries (each lane's
    // operations those of the scalar form below, in its order), lanes i < j are taken from
    // the transpose, so the block is the same mirrored triangle. The overlapping stores of
    // the columns follow the zeros.
    const v4 J0 = {Jq(0, 0), Jq(0, 1), Jq(0, 2), Jq(0, 3)};
    const v4 J1 = {Jq(1, 0), Jq(1, 1), Jq(1, 2), Jq(1, 3)};
    const v4 J2 = {Jq(2, 0), Jq(2, 1), Jq(2, 2), Jq(2, 3)};
    v4 C[4];
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j)
      C[j] = J0 * broadcast(w[6] * Jq(0, j)) + J1 * broadcast(w[7] * Jq(1, j)) + J2 * broadcast(w[8] * Jq(2, j));
    v4 T[4] = {C[0], C[1], C[2], C[3]};
    transpose4<kAvx>(T[0], T[1], T[2], T[3]);
    store(out + 6 * kStateSize + 6, C[0]);
    store(out + 7 * kStateSize + 6, CONI_SHUFFLE(C[1], T[1], 4, 1, 2, 3));
    store(out + 8 * kStateSize + 6, CONI_SHUFFLE(C[2], T[2], 4, 5, 2, 3));
    store(out + 9 * kStateSize + 6, T[3]);
    double* g = q.data();
    for (int i = 0; i < 6; ++i) g[i] = w[i] * r(i);
    store(g + 6, J0 * broadcast(w[6] * r(6)) + J1 * broadcast(w[7] * r(7)) + J2 * broadcast(w[8] * r(8)));
  } else {
    // Formed in registers, then stored once: nothing read back through Q or q.
    double block[4][4], gradient[kStateSize];
    for (int i = 0; i < 6; ++i) gradient[i] = w[i] * r(i);
    for (int j = 0; j < 4; ++j) {
      for (int i = j; i < 4; ++i)
        block[i][j] = block[j][i] = Jq(0, i) * (w[6] * Jq(0, j)) + Jq(1, i) * (w[7] * Jq(1, j)) + Jq(2, i) * (w[8] * Jq(2, j));
      gradient[6 + j] = Jq(0, j) * (w[6] * r(6)) + Jq(1, j) * (w[7] * r(7)) + Jq(2, j) * (w[8] * r(8));
    }
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) out[(6 + j) * kStateSize + 6 + i] = block[i][j];
    std::memcpy(q.data(), gradient, sizeof gradient);
  }
}

CONI_KERNEL_VARIANTS_ISA(stateCost,
                         (const StateVector& x, const StageReference& reference, const ResidualVector& weights,
                          StateMatrix& Q, StateVector& q),
                         (x, reference, weights, Q, q))

}  // namespace

void stateResidual(const StateVector& x, const StageReference& reference, ResidualVector& r, ResidualJacobian* J) {
  Eigen::Matrix<double, 3, 4> Jq;
  residualAndAttitudeJacobian(x, reference, r, J ? &Jq : nullptr);
  if (J) {
    J->setZero();
    J->block<3, 3>(0, 0).setIdentity();
    J->block<3, 3>(3, 3).setIdentity();
    J->block<3, 4>(6, 6) = Jq;
  }
}

OptimalControlProblem::OptimalControlProblem(const ControllerConfig& config)
    : config_(config), N_(config.horizon()), frames_(N_ + 1) {
  validateConfig(config_);
}

void OptimalControlProblem::setFrame(const FrameMotion& imu, const Eigen::Vector3d& world_fixed_N_mps2) {
  const double h = config_.step_s, hold = config_.beta_hold_s;
  const bool turned = !world_fixed_N_mps2.isZero(0.0);
  // One pass, each field of each node written once (no copy of imu then updates in place):
  // the same sums, so the same values.
  for (int k = 0; k <= N_; ++k) {
    const double t = k * h;
    FrameMotion& frame = frames_[k];
    frame.rate_N_radps = imu.rate_N_radps + std::min(t, hold) * imu.angular_accel_N_radps2;
    // Over stage k only its part before the hold ends: Omega at the stage's end stays exact.
    frame.angular_accel_N_radps2 = std::clamp((hold - t) / h, 0.0, 1.0) * imu.angular_accel_N_radps2;
    frame.drag_N_per_s = imu.drag_N_per_s;
    if (!turned) {
      frame.specific_force_N_mps2 = imu.specific_force_N_mps2;
      continue;
    }
    // Held over stage k: the turned value at its middle.
    const double t_mid = (k + 0.5) * h;
    const double beta_term = t_mid <= hold ? 0.5 * t_mid * t_mid : hold * (t_mid - 0.5 * hold);  // the integral of min(s, hold)
    const Eigen::Vector3d theta = imu.rate_N_radps * t_mid + beta_term * imu.angular_accel_N_radps2;
    frame.specific_force_N_mps2 =
        imu.specific_force_N_mps2 + (world_fixed_N_mps2 - quaternionFromRotationVector(-theta) * world_fixed_N_mps2);
  }
}

namespace {

ResidualVector stateWeights(const WeightsConfig& w, double scale) {
  ResidualVector weights;
  weights << w.position, w.velocity, w.attitude;
  return scale * weights;
}

InputVector inputWeights(const WeightsConfig& w) { return {w.thrust, w.rate_xy, w.rate_xy, w.rate_z}; }

// The soft |v_z| bound's residual max(0, |v_z| - b) (0 when off) and its sign.
double verticalSpeedExcess(const VerticalSpeedBoundConfig& bound, const StateVector& x, double& sign) {
  const double vz = x(5);
  sign = vz < 0.0 ? -1.0 : 1.0;
  return bound.enabled ? std::max(0.0, std::abs(vz) - bound.max_mps) : 0.0;
}

}  // namespace

double OptimalControlProblem::cost(const Plan& t, const std::vector<StageReference>& references) const {
  const ResidualVector W = stateWeights(config_.weights, 1.0), W_N = stateWeights(config_.weights, config_.weights.terminal_scale);
  const InputVector R = inputWeights(config_.weights);
  double total = 0.0;
  ResidualVector r;
  for (int k = 0; k <= N_; ++k) {
    residualAndAttitudeJacobian(t.x[k], references[k], r, nullptr);
    total += r.cwiseAbs2().dot(k < N_ ? W : W_N);
    if (k < N_) total += (t.u[k] - references[k].u).cwiseAbs2().dot(R);
    double sign;
    const double excess = verticalSpeedExcess(config_.vz_bound, t.x[k], sign);
    total += config_.vz_bound.weight * excess * excess;
  }
  return total;
}

void OptimalControlProblem::linearise(const Plan& t, const std::vector<StageReference>& references,
                                      const StateVector& x0, QpProblem& qp) const {
  if (static_cast<int>(qp.stages.size()) != N_ + 1) qp.stages.resize(N_ + 1);
  const ResidualVector W = stateWeights(config_.weights, 1.0), W_N = stateWeights(config_.weights, config_.weights.terminal_scale);
  const InputVector R = inputWeights(config_.weights);
  const InputVector lower = config_.lowerBound(), upper = config_.upperBound();
  for (int k = 0; k <= N_; ++k) {
    QpStage& s = qp.stages[k];
    stateCost(t.x[k], references[k], k < N_ ? W : W_N, s.Q, s.q);
    double sign;
    if (const double excess = verticalSpeedExcess(config_.vz_bound, t.x[k], sign); excess > 0.0) {
      // The bound's residual has the Jacobian sign(v_z) on v_z: 2 w on Q's diagonal, 2 w excess sign on q.
      s.Q(5, 5) += 2.0 * config_.vz_bound.weight;
      s.q(5) += 2.0 * config_.vz_bound.weight * excess * sign;
    }
    if (k == N_) break;
    s.R = (2.0 * R).asDiagonal();
    s.r = 2.0 * R.cwiseProduct(t.u[k] - references[k].u);
    s.lower = lower - t.u[k];
    s.upper = upper - t.u[k];
    s.d = discreteStep(t.x[k], t.u[k], frames_[k], config_.step_s, config_.substeps, &s.A, &s.B) - t.x[k + 1];
  }
  qp.dx0 = x0 - t.x[0];
}

double OptimalControlProblem::dynamicsResidual(const Plan& t, const StateVector& x0) const {
  double worst = (t.x[0] - x0).cwiseAbs().maxCoeff();
  for (int k = 0; k < N_; ++k)
    worst = std::max(worst, (discreteStep(t.x[k], t.u[k], frames_[k], config_.step_s, config_.substeps) - t.x[k + 1]).cwiseAbs().maxCoeff());
  return worst;
}

}  // namespace coni::mpc
