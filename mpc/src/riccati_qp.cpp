#include "coni/mpc/riccati_qp.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace coni::mpc {

void QpSolution::resize(int horizon) {
  dx.assign(horizon + 1, StateVector::Zero());
  du.assign(horizon, InputVector::Zero());
  costate.assign(horizon + 1, StateVector::Zero());
  active.resize(horizon, BoundSet{0, 0, 0, 0});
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

QpStatus RiccatiQpSolver::solve(const QpProblem& problem, QpSolution& solution, int max_iterations) {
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
    solution.iterations = iteration;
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

}  // namespace coni::mpc
