#include "coni/mpc/ocp.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include "coni/common/rotation.hpp"
#include "coni/mpc/solver_kind.hpp"

namespace coni::mpc {
namespace {

// kSolverKindNames as the solver field's doc, "rti (one SQP iteration per step), ... or
// ipopt", or as the list in an error message, "rti, sqp, ipopt".
std::string solverKindList(bool with_docs) {
  std::string list;
  const std::size_t n = std::size(kSolverKindNames);
  for (std::size_t i = 0; i < n; ++i) {
    const SolverKindName& entry = kSolverKindNames[i];
    if (i > 0) list += with_docs && i + 1 == n ? " or " : ", ";
    list += entry.name;
    if (with_docs && !entry.doc.empty()) list.append(" (").append(entry.doc).append(")");
  }
  return list;
}

}  // namespace

void WeightsConfig::visit(ConfigVisitor& v) {
  v.field("position", position, "on p - p_ref, per axis; [0, 1e6]");
  v.field("velocity", velocity, "on v - v_ref, per axis; [0, 1e6]");
  v.field("attitude", attitude, "on the attitude error 2 vec(q_ref^-1 q), per axis; [0, 1e6]");
  v.field("thrust", thrust, "on T - T_ref; [1e-6, 1e6]");
  v.field("rate_xy", rate_xy, "on wx and wy; [1e-6, 1e6]");
  v.field("rate_z", rate_z, "on wz; [1e-6, 1e6]");
  v.field("terminal_scale", terminal_scale, "terminal weight = this * state weight; [0, 1e3]");
}

void WeightsConfig::validate() const {
  // NaN fails every comparison below, so it is refused with the rest.
  for (int i = 0; i < 3; ++i) {
    requireField(position(i) >= 0.0 && position(i) <= 1e6, "weights.position", "in [0, 1e6]", position(i));
    requireField(velocity(i) >= 0.0 && velocity(i) <= 1e6, "weights.velocity", "in [0, 1e6]", velocity(i));
    requireField(attitude(i) >= 0.0 && attitude(i) <= 1e6, "weights.attitude", "in [0, 1e6]", attitude(i));
  }
  requireField(thrust >= 1e-6 && thrust <= 1e6, "weights.thrust", "in [1e-6, 1e6] (the QP needs positive input weights)", thrust);
  requireField(rate_xy >= 1e-6 && rate_xy <= 1e6, "weights.rate_xy", "in [1e-6, 1e6]", rate_xy);
  requireField(rate_z >= 1e-6 && rate_z <= 1e6, "weights.rate_z", "in [1e-6, 1e6]", rate_z);
  requireField(terminal_scale >= 0.0 && terminal_scale <= 1e3, "weights.terminal_scale", "in [0, 1e3]", terminal_scale);
}

void VerticalSpeedBoundConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "penalise |v_z| above max_mps (the authors' state bound, soft)");
  v.field("max_mps", max_mps, "the bound b on |v_z|; [0.05, 20] m/s");
  v.field("weight", weight, "w of the penalty w max(0, |v_z| - b)^2 at every node; [1e-3, 1e7]");
}

void VerticalSpeedBoundConfig::validate() const {
  requireField(max_mps >= 0.05 && max_mps <= 20.0, "vz_bound.max_mps", "in [0.05, 20] m/s", max_mps);
  requireField(weight >= 1e-3 && weight <= 1e7, "vz_bound.weight", "in [1e-3, 1e7]", weight);
}

void ControllerConfig::visit(ConfigVisitor& v) {
  static const std::string solver_doc = solverKindList(true);
  v.field("solver", solver, solver_doc);
  v.field("horizon_s", horizon_s, "prediction horizon: a whole number of step_s, 1 to 200 steps");
  v.field("step_s", step_s, "shooting interval; [1e-3, 1] s");
  v.field("substeps", substeps, "RK4 steps per shooting interval; [1, 100], at most 2000 over the horizon");
  v.section("weights", weights, "cost weights (the paper's authors' values by default)");
  // The input bounds are not keys: they are the modelled vehicle's limits (onboard::mpcOnVehicle).
  v.field("feedforward", feedforward, "input reference from the reference's flatness T, w (else hover)");
  v.section("vz_bound", vz_bound, "a soft bound on the vertical speed |v_z| (off in the paper)");
  v.field("qp_max_iterations", qp_max_iterations, "active-set iterations per QP; [0, 10000]");
  v.field("sqp_max_iterations", sqp_max_iterations, "solver sqp: iterations per step; [1, 1000]");
  v.field("sqp_tolerance", sqp_tolerance, "solver sqp: stop when a step moves no variable more than this; (1e-15, 1]");
}

void ControllerConfig::validate() const {
  // The ranges keep every step's work bounded (no hang from an iteration cap of 2e9 with a
  // tolerance of 1e-300) and every value physical; NaN fails every comparison.
  if (!parseSolverKind(solver)) throw InputError("solver: unknown solver '" + solver + "' (known: " + solverKindList(false) + ")");
  requireField(step_s >= 1e-3 && step_s <= 1.0, "step_s", "in [1e-3, 1] s", step_s);
  requireField(horizon_s >= step_s && horizon_s <= 200.0 * step_s, "horizon_s", "between 1 and 200 steps of step_s", horizon_s);
  requireField(std::abs(horizon_s / step_s - std::round(horizon_s / step_s)) < 1e-9, "horizon_s",
               "a whole number of step_s", horizon_s);
  requireField(substeps >= 1 && substeps <= 100, "substeps", "in [1, 100]", substeps);
  requireField(horizon() * substeps <= 2000, "substeps", "at most 2000 RK4 steps over the horizon (horizon_s / step_s * substeps)",
               substeps);
  weights.validate();
  vz_bound.validate();
  requireField(thrust_min_mps2 >= 0.0 && thrust_min_mps2 < kGravity_mps2, "thrust_min_mps2", "in [0, 9.81) (below hover)",
               thrust_min_mps2);
  requireField(thrust_max_mps2 > kGravity_mps2 && thrust_max_mps2 <= 1e3, "thrust_max_mps2", "in (9.81, 1e3] (above hover)",
               thrust_max_mps2);
  requireField(rate_max_xy_radps > 0.0 && rate_max_xy_radps <= 1e3, "rate_max_xy_radps", "in (0, 1e3]", rate_max_xy_radps);
  requireField(rate_max_z_radps > 0.0 && rate_max_z_radps <= 1e3, "rate_max_z_radps", "in (0, 1e3]", rate_max_z_radps);
  requireField(beta_hold_s >= 0.0, "beta_hold_s", "at least 0 s (infinite: the whole horizon)", beta_hold_s);
  requireField(qp_max_iterations >= 0 && qp_max_iterations <= 10000, "qp_max_iterations", "in [0, 10000]", qp_max_iterations);
  requireField(sqp_max_iterations >= 1 && sqp_max_iterations <= 1000, "sqp_max_iterations", "in [1, 1000]", sqp_max_iterations);
  requireField(sqp_tolerance > 1e-15 && sqp_tolerance <= 1.0, "sqp_tolerance", "in (1e-15, 1]", sqp_tolerance);
}

int ControllerConfig::horizon() const { return static_cast<int>(std::lround(horizon_s / step_s)); }

void Trajectory::resize(int horizon) {
  x.assign(horizon + 1, StateVector::Zero());
  u.assign(horizon, InputVector::Zero());
}

namespace {

// r(x) and the attitude rows' Jacobian d(r_6..8)/dq (the rest of J is constant: identity on
// p and v). q_ref^-1 (x) q is written out: left(q_ref^-1) q without the 4 x 4 matrix.
void residualAndAttitudeJacobian(const StateVector& x, const StageReference& reference, ResidualVector& r,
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
  config_.validate();
}

void OptimalControlProblem::setFrame(const FrameMotion& imu, const Eigen::Vector3d& world_fixed_N_mps2) {
  const double h = config_.step_s, hold = config_.beta_hold_s;
  for (int k = 0; k <= N_; ++k) {
    const double t = k * h;
    frames_[k] = imu;
    frames_[k].rate_N_radps += std::min(t, hold) * imu.angular_accel_N_radps2;
    // Over stage k only its part before the hold ends: Omega at the stage's end stays exact.
    frames_[k].angular_accel_N_radps2 = std::clamp((hold - t) / h, 0.0, 1.0) * imu.angular_accel_N_radps2;
  }
  if (world_fixed_N_mps2.isZero(0.0)) return;
  for (int k = 0; k <= N_; ++k) {
    // Held over stage k: the turned value at its middle.
    const double t = (k + 0.5) * h;
    const double beta_term = t <= hold ? 0.5 * t * t : hold * (t - 0.5 * hold);  // the integral of min(s, hold)
    const Eigen::Vector3d theta = imu.rate_N_radps * t + beta_term * imu.angular_accel_N_radps2;
    frames_[k].specific_force_N_mps2 += world_fixed_N_mps2 - quaternionFromRotationVector(-theta) * world_fixed_N_mps2;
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

double OptimalControlProblem::cost(const Trajectory& t, const std::vector<StageReference>& references) const {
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

void OptimalControlProblem::linearise(const Trajectory& t, const std::vector<StageReference>& references,
                                      const StateVector& x0, QpProblem& qp) const {
  if (static_cast<int>(qp.stages.size()) != N_ + 1) qp.stages.resize(N_ + 1);
  const ResidualVector W = stateWeights(config_.weights, 1.0), W_N = stateWeights(config_.weights, config_.weights.terminal_scale);
  const InputVector R = inputWeights(config_.weights);
  const InputVector lower = config_.lowerBound(), upper = config_.upperBound();
  ResidualVector r;
  Eigen::Matrix<double, 3, 4> Jq;
  for (int k = 0; k <= N_; ++k) {
    QpStage& s = qp.stages[k];
    residualAndAttitudeJacobian(t.x[k], references[k], r, &Jq);
    const ResidualVector& weights = k < N_ ? W : W_N;
    // Gauss-Newton: the cost's Hessian 2 J'WJ and gradient 2 J'W r, from J's structure
    // (identity on p and v, Jq on q): Q is block diagonal.
    const Eigen::Vector3d wq = 2.0 * weights.tail<3>();
    s.Q.setZero();
    for (int i = 0; i < 6; ++i) s.Q(i, i) = 2.0 * weights(i);
    s.Q.block<4, 4>(6, 6) = Jq.transpose().lazyProduct(wq.asDiagonal() * Jq);
    s.q.head<6>() = 2.0 * weights.head<6>().cwiseProduct(r.head<6>());
    s.q.tail<4>() = Jq.transpose().lazyProduct(wq.cwiseProduct(r.tail<3>()));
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

double OptimalControlProblem::dynamicsResidual(const Trajectory& t, const StateVector& x0) const {
  double worst = (t.x[0] - x0).cwiseAbs().maxCoeff();
  for (int k = 0; k < N_; ++k)
    worst = std::max(worst, (discreteStep(t.x[k], t.u[k], frames_[k], config_.step_s, config_.substeps) - t.x[k + 1]).cwiseAbs().maxCoeff());
  return worst;
}

}  // namespace coni::mpc
