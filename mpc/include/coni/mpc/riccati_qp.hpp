#pragma once
// The structured QP of one Gauss-Newton SQP iteration of the optimal control problem, in
// deviations (dx, du) from the linearisation point, and its solver: a primal active-set
// method on the input bounds whose every iteration is one Riccati recursion, O(N).
//
//   min  sum_k 1/2 dx'Q dx + q'dx + 1/2 du'R du + r'du  +  1/2 dx_N'Q_N dx_N + q_N'dx_N
//   s.t. dx_0 = given,  dx_{k+1} = A_k dx_k + B_k du_k + d_k,  lower_k <= du_k <= upper_k
//
// Everything is fixed-size and sized once: a solve allocates nothing.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coni/mpc/relative_model.hpp"

namespace coni::mpc {

using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;
using InputMatrix = Eigen::Matrix<double, kInputSize, kInputSize>;
using FeedbackMatrix = Eigen::Matrix<double, kInputSize, kStateSize>;

struct QpStage {
  StateJacobian A = StateJacobian::Zero();  // dynamics to the next stage (not used at k = N)
  InputJacobian B = InputJacobian::Zero();
  StateVector d = StateVector::Zero();      // the multiple-shooting gap f(x_k, u_k) - x_{k+1}
  StateMatrix Q = StateMatrix::Zero();
  StateVector q = StateVector::Zero();
  InputMatrix R = InputMatrix::Identity();  // positive definite
  InputVector r = InputVector::Zero();
  InputVector lower = InputVector::Constant(-1e20), upper = InputVector::Constant(1e20);  // on du
};

struct QpProblem {
  std::vector<QpStage> stages;  // N + 1; the last holds only the terminal Q, q
  StateVector dx0 = StateVector::Zero();
  int horizon() const { return static_cast<int>(stages.size()) - 1; }
};

// Working set: -1 at the lower bound, +1 at the upper, 0 free.
using BoundSet = std::array<std::int8_t, kInputSize>;

struct QpSolution {
  std::vector<StateVector> dx;      // N + 1
  std::vector<InputVector> du;      // N
  std::vector<StateVector> costate; // lambda_k = P_k dx_k + p_k, N + 1
  std::vector<BoundSet> active;     // N; in: the warm-start working set, out: the final one
  int iterations = 0;
  void resize(int horizon);
};

enum class QpStatus { kSolved, kMaxIterations, kNonFinite };

class RiccatiQpSolver {
 public:
  void resize(int horizon);
  // Starts from du = 0 (which must be feasible) and the working set in `solution.active`
  // (entries whose bound is not active at du = 0 are dropped).
  QpStatus solve(const QpProblem& problem, QpSolution& solution, int max_iterations);

  // Workspace of one stage of the Riccati recursion: the cost-to-go P, p (P kept as padded
  // columns) and the affine policy du = K dx + k (K kept as padded rows).
  struct alignas(32) Stage {
    double P[kStateSize][12];
    double p[12];
    double K[kInputSize][12];
    double k[kInputSize];
  };

 private:
  // The equality-constrained QP with the working set's inputs fixed at their bounds; the
  // recursion of stages above `first_stale` is kept from the last call (their working set
  // is unchanged).
  void solveWithWorkingSet(const QpProblem& problem, const std::vector<BoundSet>& active, int first_stale);
  std::vector<Stage> stages_;
  std::vector<StateVector> eqp_dx_, eqp_costate_;
  std::vector<InputVector> eqp_du_;
};

}  // namespace coni::mpc
