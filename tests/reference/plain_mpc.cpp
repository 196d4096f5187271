// Test-only copies of the controller's kernels as of the commit before they were made fast
// (see plain_mpc.hpp). Kept verbatim apart from the namespace and the QP's iteration count,
// an out-parameter here (the fast solver's QpInfo has it): do not optimise.
#include "plain_mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Cholesky>

#include "coni/common/rotation.hpp"

namespace coni::mpc::plain {
namespace {

// fx X for the continuous Jacobian's structure: p_dot depends on v alone, v_dot on all, and
// q_dot on q alone. Less than half the products of a dense 10 x 10 multiply, exactly.
template <int Columns>
Eigen::Matrix<double, kStateSize, Columns> timesDynamicsJacobian(const StateJacobian& fx,
                                                                  const Eigen::Matrix<double, kStateSize, Columns>& X) {
  Eigen::Matrix<double, kStateSize, Columns> out;
  out.template topRows<3>() = X.template middleRows<3>(3);
  out.template middleRows<3>(3) = fx.block<3, 3>(3, 0).lazyProduct(X.template topRows<3>()) +
                                  fx.block<3, 3>(3, 3).lazyProduct(X.template middleRows<3>(3)) +
                                  fx.block<3, 4>(3, 6).lazyProduct(X.template bottomRows<4>());
  out.template bottomRows<4>() = fx.block<4, 4>(6, 6).lazyProduct(X.template bottomRows<4>());
  return out;
}

}  // namespace

StateVector discreteStep(const StateVector& x, const InputVector& u, const FrameMotion& frame, double step_s,
                         int substeps, StateJacobian* A, InputJacobian* B) {
  const double h = step_s / substeps;
  const bool with_jacobians = A != nullptr || B != nullptr;
  StateVector state = x;
  StateJacobian total_A = StateJacobian::Identity();
  InputJacobian total_B = InputJacobian::Zero();
  FrameMotion start = frame;
  for (int s = 0; s < substeps; ++s) {
    const FrameMotion middle = frameAfter(start, 0.5 * h), end = frameAfter(start, h);
    if (!with_jacobians) {
      state = rk4Step(state, u, h, [&](double tau) { return tau == 0.0 ? start : (tau < h ? middle : end); });
    } else {
      // k_i = f(x + c_i h k_{i-1}); dk_i = F_x (I + c_i h dk_{i-1}/dx) and likewise for u.
      // lazyProduct: for these small fixed sizes a plain loop beats the blocked GEMM kernel;
      // timesDynamicsJacobian also skips the Jacobian's zero blocks.
      StateJacobian fx;
      InputJacobian fu;
      const StateVector x1 = state;
      relativeDynamicsJacobians(x1, u, start, fx, fu);
      const StateVector k1 = relativeDynamics(x1, u, start);
      const StateJacobian K1x = fx;
      const InputJacobian K1u = fu;

      const StateVector x2 = state + 0.5 * h * k1;
      relativeDynamicsJacobians(x2, u, middle, fx, fu);
      const StateVector k2 = relativeDynamics(x2, u, middle);
      const StateJacobian K2x = fx + 0.5 * h * timesDynamicsJacobian(fx, K1x);
      const InputJacobian K2u = fu + 0.5 * h * timesDynamicsJacobian(fx, K1u);

      const StateVector x3 = state + 0.5 * h * k2;
      relativeDynamicsJacobians(x3, u, middle, fx, fu);
      const StateVector k3 = relativeDynamics(x3, u, middle);
      const StateJacobian K3x = fx + 0.5 * h * timesDynamicsJacobian(fx, K2x);
      const InputJacobian K3u = fu + 0.5 * h * timesDynamicsJacobian(fx, K2u);

      const StateVector x4 = state + h * k3;
      relativeDynamicsJacobians(x4, u, end, fx, fu);
      const StateVector k4 = relativeDynamics(x4, u, end);
      const StateJacobian K4x = fx + h * timesDynamicsJacobian(fx, K3x);
      const InputJacobian K4u = fu + h * timesDynamicsJacobian(fx, K3u);

      state += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      const StateJacobian step_A = StateJacobian::Identity() + (h / 6.0) * (K1x + 2.0 * K2x + 2.0 * K3x + K4x);
      const InputJacobian step_B = (h / 6.0) * (K1u + 2.0 * K2u + 2.0 * K3u + K4u);
      if (s == 0) {  // one substep: the products with the identity and zero are skipped
        total_A = step_A;
        total_B = step_B;
      } else {
        total_B = (step_A.lazyProduct(total_B) + step_B).eval();  // lazy products alias: evaluate first
        total_A = step_A.lazyProduct(total_A).eval();
      }
    }
    start = end;
  }
  if (A) *A = total_A;
  if (B) *B = total_B;
  return state;
}

void RiccatiQpSolver::resize(int horizon) {
  P_.resize(horizon + 1);
  p_.resize(horizon + 1);
  K_.resize(horizon);
  k_.resize(horizon);
  eqp_dx_.resize(horizon + 1);
  eqp_costate_.resize(horizon + 1);
  eqp_du_.resize(horizon);
}

void RiccatiQpSolver::solveWithWorkingSet(const QpProblem& problem, const std::vector<BoundSet>& active) {
  const int N = problem.horizon();
  P_[N] = problem.stages[N].Q;
  p_[N] = problem.stages[N].q;
  for (int k = N - 1; k >= 0; --k) {
    const QpStage& s = problem.stages[k];
    const StateMatrix& P = P_[k + 1];
    const StateVector& p = p_[k + 1];
    const InputJacobian PB = P.lazyProduct(s.B);  // small fixed sizes: no blocked GEMM
    InputMatrix H = s.R + s.B.transpose().lazyProduct(PB);
    FeedbackMatrix G = PB.transpose().lazyProduct(s.A);
    InputVector g = s.r + s.B.transpose() * (P * s.d + p);
    // Inputs in the working set are fixed at their bounds: their rows become du_j = bound,
    // and their known values move to the free rows' right-hand side.
    InputVector fixed = InputVector::Zero();
    for (int j = 0; j < kInputSize; ++j)
      if (active[k][j] != 0) fixed(j) = active[k][j] < 0 ? s.lower(j) : s.upper(j);
    for (int j = 0; j < kInputSize; ++j) {
      if (active[k][j] == 0) continue;
      g += H.col(j) * fixed(j);
      H.row(j).setZero();
      H.col(j).setZero();
      H(j, j) = 1.0;
      G.row(j).setZero();
      g(j) = -fixed(j);
    }
    const Eigen::LLT<InputMatrix> llt(H);
    K_[k] = -llt.solve(G);
    k_[k] = -llt.solve(g);
    // The cost-to-go of the affine policy du = K dx + k, valid for any K and k (and so for
    // the fixed inputs): P = Q + K'RK + (A+BK)'P(A+BK), p likewise.
    const StateMatrix closed = s.A + s.B.lazyProduct(K_[k]);
    const StateVector drift = s.B * k_[k] + s.d;
    const StateMatrix P_closed = P.lazyProduct(closed);
    P_[k] = s.Q + K_[k].transpose().lazyProduct(s.R.lazyProduct(K_[k])) + closed.transpose().lazyProduct(P_closed);
    P_[k] = 0.5 * (P_[k] + P_[k].transpose()).eval();
    p_[k] = s.q + K_[k].transpose() * (s.R * k_[k] + s.r) + closed.transpose() * (P * drift + p);
  }
  eqp_dx_[0] = problem.dx0;
  for (int k = 0; k < N; ++k) {
    const QpStage& s = problem.stages[k];
    eqp_du_[k] = K_[k] * eqp_dx_[k] + k_[k];
    eqp_dx_[k + 1] = s.A * eqp_dx_[k] + s.B * eqp_du_[k] + s.d;
  }
  for (int k = 0; k <= N; ++k) eqp_costate_[k] = P_[k] * eqp_dx_[k] + p_[k];
}

QpStatus RiccatiQpSolver::solve(const QpProblem& problem, QpSolution& solution, int max_iterations, int& iterations) {
  const int N = problem.horizon();
  if (static_cast<int>(P_.size()) != N + 1) resize(N);
  if (static_cast<int>(solution.du.size()) != N) solution.resize(N);
  // The start du = 0; keep only working-set entries whose bound is active there.
  constexpr double kTight = 1e-12;
  for (int k = 0; k < N; ++k) {
    solution.du[k].setZero();
    for (int j = 0; j < kInputSize; ++j) {
      const std::int8_t a = solution.active[k][j];
      if ((a < 0 && std::abs(problem.stages[k].lower(j)) > kTight) || (a > 0 && std::abs(problem.stages[k].upper(j)) > kTight))
        solution.active[k][j] = 0;
    }
  }
  bool have_point = false;  // the current point's dx are known only after the first EQP
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    iterations = iteration;
    solveWithWorkingSet(problem, solution.active);
    if (!eqp_dx_[N].allFinite()) return QpStatus::kNonFinite;
    if (!have_point) {
      // dx at du = 0 follows from the dynamics alone.
      solution.dx[0] = problem.dx0;
      for (int k = 0; k < N; ++k) solution.dx[k + 1] = problem.stages[k].A * solution.dx[k] + problem.stages[k].d;
      have_point = true;
    }
    // Step from the current point towards the EQP solution, as far as the bounds allow.
    double step = 1.0;
    int block_stage = -1, block_input = -1;
    std::int8_t block_side = 0;
    for (int k = 0; k < N; ++k) {
      const QpStage& s = problem.stages[k];
      for (int j = 0; j < kInputSize; ++j) {
        if (solution.active[k][j] != 0) continue;
        const double from = solution.du[k](j), to = eqp_du_[k](j), delta = to - from;
        if (to < s.lower(j) && delta < 0.0) {
          const double limit = (s.lower(j) - from) / delta;
          if (limit < step) step = limit, block_stage = k, block_input = j, block_side = -1;
        } else if (to > s.upper(j) && delta > 0.0) {
          const double limit = (s.upper(j) - from) / delta;
          if (limit < step) step = limit, block_stage = k, block_input = j, block_side = +1;
        }
      }
    }
    step = std::max(0.0, step);
    for (int k = 0; k < N; ++k) solution.du[k] += step * (eqp_du_[k] - solution.du[k]);
    for (int k = 0; k <= N; ++k) solution.dx[k] += step * (eqp_dx_[k] - solution.dx[k]);
    if (block_stage >= 0) {
      solution.active[block_stage][block_input] = block_side;
      solution.du[block_stage](block_input) = block_side < 0 ? problem.stages[block_stage].lower(block_input)
                                                             : problem.stages[block_stage].upper(block_input);
      continue;
    }
    // At the EQP optimum: every working-set multiplier must have the right sign.
    for (int k = 0; k <= N; ++k) solution.costate[k] = eqp_costate_[k];
    double worst = -1e-10;
    int worst_stage = -1, worst_input = -1;
    for (int k = 0; k < N; ++k) {
      const QpStage& s = problem.stages[k];
      const InputVector gradient = s.R * solution.du[k] + s.r + s.B.transpose() * eqp_costate_[k + 1];
      for (int j = 0; j < kInputSize; ++j) {
        if (solution.active[k][j] == 0) continue;
        // At a lower bound the cost must rise with du_j (gradient >= 0); at an upper, fall.
        const double multiplier = solution.active[k][j] < 0 ? gradient(j) : -gradient(j);
        if (multiplier < worst) worst = multiplier, worst_stage = k, worst_input = j;
      }
    }
    if (worst_stage < 0) return QpStatus::kSolved;
    solution.active[worst_stage][worst_input] = 0;
  }
  return QpStatus::kMaxIterations;
}

namespace {

ResidualVector stateWeights(const WeightsConfig& w, double scale) {
  ResidualVector weights;
  weights << w.position, w.velocity, w.attitude;
  return scale * weights;
}

InputVector inputWeights(const WeightsConfig& w) { return {w.thrust, w.rate_xy, w.rate_xy, w.rate_z}; }

}  // namespace

// The state residual as it was (ocp.cpp): through left(q_ref^-1) as a 4 x 4 matrix.
void stateResidual(const StateVector& x, const StageReference& reference, ResidualVector& r, ResidualJacobian* J) {
  const Eigen::Vector4d q = x.segment<4>(6);
  const Eigen::Quaterniond ref_inverse = reference.q_NB.conjugate();
  const Eigen::Matrix4d left = quaternionLeftMatrix(toWxyz(ref_inverse));
  const Eigen::Vector4d error = left * q;  // q_ref^-1 (x) q
  const double sign = error(0) < 0.0 ? -1.0 : 1.0;  // the shorter way round: q and -q are one attitude
  r.segment<3>(0) = x.segment<3>(0) - reference.p_N_m;
  r.segment<3>(3) = x.segment<3>(3) - reference.v_N_mps;
  r.segment<3>(6) = 2.0 * sign * error.tail<3>();
  if (J) {
    J->setZero();
    J->block<3, 3>(0, 0).setIdentity();
    J->block<3, 3>(3, 3).setIdentity();
    J->block<3, 4>(6, 6) = 2.0 * sign * left.bottomRows<3>();
  }
}

void linearise(const OptimalControlProblem& ocp, const Plan& t, const std::vector<StageReference>& references,
               const StateVector& x0, QpProblem& qp) {
  const ControllerConfig& config_ = ocp.config();
  const int N_ = ocp.horizon();
  if (static_cast<int>(qp.stages.size()) != N_ + 1) qp.stages.resize(N_ + 1);
  const ResidualVector W = stateWeights(config_.weights, 1.0), W_N = stateWeights(config_.weights, config_.weights.terminal_scale);
  const InputVector R = inputWeights(config_.weights);
  const InputVector lower = config_.lowerBound(), upper = config_.upperBound();
  ResidualVector r;
  ResidualJacobian J;
  for (int k = 0; k <= N_; ++k) {
    QpStage& s = qp.stages[k];
    plain::stateResidual(t.x[k], references[k], r, &J);
    const ResidualVector& weights = k < N_ ? W : W_N;
    // Gauss-Newton: the cost's Hessian 2 J'WJ and gradient 2 J'W r.
    const ResidualJacobian WJ = (2.0 * weights).asDiagonal() * J;
    s.Q = J.transpose().lazyProduct(WJ);  // small fixed sizes: no blocked GEMM
    s.q.noalias() = 2.0 * J.transpose() * weights.cwiseProduct(r);
    // The soft |v_z| bound as one more residual rho = |v_z| - b where positive, its Jacobian
    // row sign(v_z) e_5: Q += 2 w J_b' J_b, q += 2 w J_b' rho, dense as the rest.
    const VerticalSpeedBoundConfig& bound = config_.vz_bound;
    if (bound.enabled && std::abs(t.x[k](5)) > bound.max_mps) {
      Eigen::Matrix<double, 1, kStateSize> Jb = Eigen::Matrix<double, 1, kStateSize>::Zero();
      Jb(5) = t.x[k](5) < 0.0 ? -1.0 : 1.0;
      const double rho = std::abs(t.x[k](5)) - bound.max_mps;
      s.Q += 2.0 * bound.weight * Jb.transpose() * Jb;
      s.q += 2.0 * bound.weight * rho * Jb.transpose();
    }
    if (k == N_) break;
    s.R = (2.0 * R).asDiagonal();
    s.r = 2.0 * R.cwiseProduct(t.u[k] - references[k].u);
    s.lower = lower - t.u[k];
    s.upper = upper - t.u[k];
    s.d = plain::discreteStep(t.x[k], t.u[k], ocp.frame(k), config_.step_s, config_.substeps, &s.A, &s.B) - t.x[k + 1];
  }
  qp.dx0 = x0 - t.x[0];
}

namespace {

bool finite(const RelativeState& s) {
  return s.p_N_m.allFinite() && s.v_N_mps.allFinite() && s.q_NB.coeffs().allFinite() && s.q_NB.norm() > 0.5;
}
bool finite(const FrameMotion& f) {
  return f.specific_force_N_mps2.allFinite() && f.rate_N_radps.allFinite() && f.angular_accel_N_radps2.allFinite();
}
void normaliseAttitude(StateVector& x) {
  const double norm = x.segment<4>(6).norm();
  if (norm > 0.0) x.segment<4>(6) /= norm;
}

}  // namespace

Controller::Controller(const ControllerConfig& config) : ocp_(config) {
  const int N = ocp_.horizon();
  qp_.stages.resize(N + 1);
  qp_solver_.resize(N);
  qp_solution_.resize(N);
  plan_.resize(N);
  good_plan_.resize(N);
}

void Controller::initialise(const StateVector& x0, const std::vector<StageReference>& references) {
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  plan_.x[0] = x0;
  for (int k = 0; k < N; ++k) {
    plan_.u[k] = references[k].u.cwiseMax(c.lowerBound()).cwiseMin(c.upperBound());
    plan_.x[k + 1] = plain::discreteStep(plan_.x[k], plan_.u[k], ocp_.frame(k), c.step_s, c.substeps);
  }
  for (auto& a : qp_solution_.active) a = BoundSet{0, 0, 0, 0};
  have_plan_ = true;
}

void Controller::shift(double elapsed_s) {
  // The plan moves on by elapsed / step of a shooting interval (the controller runs faster
  // than the interval): interpolate each node towards the next. Bounds are convex, so the
  // shifted inputs stay feasible.
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  double remaining = std::max(0.0, elapsed_s) / c.step_s;
  while (remaining > 1e-12) {
    const double s = std::min(1.0, remaining);
    remaining -= s;
    const StateVector beyond = plain::discreteStep(plan_.x[N], plan_.u[N - 1], ocp_.frame(N), c.step_s, c.substeps);
    for (int k = 0; k < N; ++k) {
      plan_.x[k] = (1.0 - s) * plan_.x[k] + s * plan_.x[k + 1];
      if (k + 1 < N) plan_.u[k] = (1.0 - s) * plan_.u[k] + s * plan_.u[k + 1];
    }
    plan_.x[N] = (1.0 - s) * plan_.x[N] + s * beyond;
  }
  for (auto& x : plan_.x) normaliseAttitude(x);
}

void Controller::prepare(double t_s, const FrameMotion& imu, const std::vector<StageReference>& references) {
  ocp_.setFrame(imu);
  references_ = &references;
  step_time_s_ = t_s;
  if (have_plan_) shift(t_s - plan_time_s_);
  plan_time_s_ = t_s;
  // Linearise at the shifted plan; the initial-state deviation is set in feedback().
  if (have_plan_) linearise(ocp_, plan_, references, plan_.x[0], qp_);
  prepared_ = true;
}

Command Controller::finish(const InputVector& u) const {
  const ControllerConfig& c = ocp_.config();
  const InputVector clamped = u.allFinite() ? InputVector(u.cwiseMax(c.lowerBound()).cwiseMin(c.upperBound()))
                                            : Command{}.toVector();
  return {clamped(0), clamped.tail<3>()};
}

Command Controller::fallback(double t_s, SolveInfo& info, SolveStatus status) {
  info.status = status;
  info.fallback = true;
  if (!have_good_) {
    have_plan_ = false;
    return finish(Command{}.toVector());  // hover
  }
  // The last good plan, shifted to now; it also becomes the warm start again.
  plan_ = good_plan_;
  plan_time_s_ = good_time_s_;
  shift(t_s - good_time_s_);
  plan_time_s_ = t_s;
  have_plan_ = true;
  return finish(plan_.u[0]);
}

Command Controller::feedback(const RelativeState& estimate, SolveInfo& info) {
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  const std::vector<StageReference>& references = *references_;
  const StateVector x0 = estimate.toVector();
  if (!have_plan_) {
    initialise(x0, references);
    linearise(ocp_, plan_, references, x0, qp_);
  }
  {  // solvers rti and sqp (the Ipopt backend is not a kernel)
    const int iterations = c.solver == "rti" ? 1 : c.sqp_max_iterations;
    bool converged = false;
    for (int iteration = 0; iteration < iterations && !converged; ++iteration) {
      if (iteration > 0) linearise(ocp_, plan_, references, x0, qp_);
      qp_.dx0 = x0 - plan_.x[0];
      info.gap_norm = 0.0;
      for (int k = 0; k < N; ++k) info.gap_norm = std::max(info.gap_norm, qp_.stages[k].d.cwiseAbs().maxCoeff());
      int qp_iterations = 0;
      const QpStatus qp_status = qp_solver_.solve(qp_, qp_solution_, c.qp_max_iterations, qp_iterations);
      info.qp_iterations += qp_iterations;
      info.sqp_iterations = iteration + 1;
      if (qp_status == QpStatus::kNonFinite) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
      if (qp_status != QpStatus::kSolved) return fallback(step_time_s_, info, SolveStatus::kQpFailed);
      double step = 0.0;
      for (int k = 0; k <= N; ++k) {
        plan_.x[k] += qp_solution_.dx[k];
        step = std::max(step, qp_solution_.dx[k].cwiseAbs().maxCoeff());
        if (k < N) {
          plan_.u[k] += qp_solution_.du[k];
          step = std::max(step, qp_solution_.du[k].cwiseAbs().maxCoeff());
        }
      }
      info.step_norm = step;
      if (!std::isfinite(step)) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
      converged = step < c.sqp_tolerance;
    }
    if (c.solver == "sqp" && !converged) info.status = SolveStatus::kMaxIterations;
  }
  for (int k = 0; k < N; ++k)  // the QP keeps inputs within bounds; clip its round-off
    plan_.u[k] = plan_.u[k].cwiseMax(c.lowerBound()).cwiseMin(c.upperBound());
  info.cost = ocp_.cost(plan_, references);
  if (!std::isfinite(info.cost) || !plan_.u[0].allFinite()) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
  good_plan_ = plan_;
  good_time_s_ = step_time_s_;
  have_good_ = true;
  return finish(plan_.u[0]);
}

Command Controller::step(double t_s, const RelativeState& estimate, const FrameMotion& imu,
                         const std::vector<StageReference>& references, SolveInfo& info) noexcept {
  const auto started = std::chrono::steady_clock::now();
  info = SolveInfo{};
  Command command;
  try {
    bool valid = finite(estimate) && finite(imu) && std::isfinite(t_s) &&
                 static_cast<int>(references.size()) == ocp_.horizon() + 1;
    for (const StageReference& r : references)
      valid = valid && r.p_N_m.allFinite() && r.v_N_mps.allFinite() && r.q_NB.coeffs().allFinite() && r.u.allFinite();
    if (!valid) {
      command = fallback(t_s, info, SolveStatus::kInvalidInput);
    } else {
      prepare(t_s, imu, references);
      command = feedback(estimate, info);
    }
  } catch (...) {
    command = finish(Command{}.toVector());
    info.status = SolveStatus::kSolverFailed;
    info.fallback = true;
    have_plan_ = false;
  }
  info.time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - started).count();
  return command;
}

}  // namespace coni::mpc::plain
