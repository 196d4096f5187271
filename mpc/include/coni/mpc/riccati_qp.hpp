#pragma once
// The structured QP of one Gauss-Newton SQP iteration of the optimal control problem, in
// deviations (dx, du) from the linearisation point, and its solver: a primal active-set
// method on the input bounds whose every iteration is one Riccati recursion, O(N).
//
//   min  sum_k 1/2 dx'Q dx + q'dx + 1/2 du'R du + r'du  +  1/2 dx_N'Q_N dx_N + q_N'dx_N
//   s.t. dx_0 = given,  dx_{k+1} = A_k dx_k + B_k du_k + d_k,  lower_k <= du_k <= upper_k
//
// The interface is hpipm's and OSQP's: settings with named defaults, an info struct, an
// opaque workspace. Everything is sized once: a solve allocates nothing.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "coni/mpc/relative_model.hpp"

namespace coni::mpc {

using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;
using InputMatrix = Eigen::Matrix<double, kInputSize, kInputSize>;
using FeedbackMatrix = Eigen::Matrix<double, kInputSize, kStateSize>;

// A bound of this size is no bound (QpStage's default): far beyond any input, and finite, so
// that the step-length arithmetic against it stays finite.
inline constexpr double kQpInfinity = 1e20;

struct QpStage {
  StateJacobian A = StateJacobian::Zero();  // dynamics to the next stage (not used at k = N)
  InputJacobian B = InputJacobian::Zero();
  StateVector d = StateVector::Zero();      // the multiple-shooting gap f(x_k, u_k) - x_{k+1}
  StateMatrix Q = StateMatrix::Zero();
  StateVector q = StateVector::Zero();
  InputMatrix R = InputMatrix::Identity();  // positive definite
  InputVector r = InputVector::Zero();
  InputVector lower = InputVector::Constant(-kQpInfinity), upper = InputVector::Constant(kQpInfinity);  // on du
};

struct QpProblem {
  std::vector<QpStage> stages;  // N + 1; the last holds only the terminal Q, q
  StateVector dx0 = StateVector::Zero();
  int horizon() const { return static_cast<int>(stages.size()) - 1; }
};

struct QpSettings {
  // Active-set iterations (one Riccati recursion each) before kMaxIterations. Each adds or
  // drops one bound; warm-started from the last step's working set, the controller's QPs
  // take one to a few, and 100 leaves room for a cold start with many bounds active.
  int max_iterations = 100;
  // A warm-start working-set entry is kept only if its bound is this close to du = 0, where
  // the method starts (it must hold there); the shifted plan's inputs sit on their bounds
  // to round-off.
  double warm_start_bound_tolerance = 1e-12;
  // A working-set multiplier counts as wrong-signed, and its bound leaves the set, only
  // beyond this: round-off in a multiplier of an active bound must not make the method
  // cycle between two working sets.
  double multiplier_tolerance = 1e-10;
  // hpipm's comp_res_exit: QpInfo::stationarity_residual computed on exit (N small
  // products). A check of the solve; the controller's step leaves it off.
  bool compute_residual_on_exit = true;
};

enum class QpStatus { kSolved, kMaxIterations, kNonFinite };

// The multipliers and residuals describe the last equality-constrained optimum the method
// reached (with kSolved, the returned solution); NaN when it reached none.
struct QpInfo {
  QpStatus status = QpStatus::kSolved;
  int iterations = 0;                    // active-set iterations
  // max |grad L| over dx and du at the solution, costates and bound multipliers (L below):
  // round-off at an optimum. NaN when not computed (QpSettings::compute_residual_on_exit).
  double stationarity_residual = 0.0;
  // The largest |y| among working-set bounds whose multiplier has the wrong sign (0 when
  // every one has its sign, as at the optimum; below multiplier_tolerance with kSolved).
  double wrong_sign_multiplier = 0.0;
};

// Working set: -1 at the lower bound, +1 at the upper, 0 free.
using BoundSet = std::array<std::int8_t, kInputSize>;

// The multipliers of L = cost + sum_k lambda_{k+1}'(A_k dx_k + B_k du_k + d_k - dx_{k+1})
// + lambda_0'(dx0 - dx_0) + sum_k y_k'du_k, with y in the bounds' normal cone (OSQP's sign:
// y_j > 0 where the upper bound holds du_j, < 0 where the lower one does, 0 where du_j is
// free). At the solution grad L = 0:
//   Q dx_k + q + A_k'lambda_{k+1} - lambda_k = 0,  R du_k + r + B_k'lambda_{k+1} + y_k = 0.
// costate and bound_multiplier are the last equality-constrained optimum's (as QpInfo's).
struct QpSolution {
  std::vector<StateVector> dx;                // N + 1
  std::vector<InputVector> du;                // N
  std::vector<StateVector> costate;           // lambda_k = P_k dx_k + p_k, N + 1
  std::vector<InputVector> bound_multiplier;  // y_k, N
  std::vector<BoundSet> active;               // N; in: the warm-start working set, out: the final one
  void resize(int horizon);
};

class RiccatiQpSolver {
 public:
  RiccatiQpSolver();
  explicit RiccatiQpSolver(int horizon);
  RiccatiQpSolver(const RiccatiQpSolver& other);
  RiccatiQpSolver(RiccatiQpSolver&& other) noexcept;
  RiccatiQpSolver& operator=(const RiccatiQpSolver& other);
  RiccatiQpSolver& operator=(RiccatiQpSolver&& other) noexcept;
  ~RiccatiQpSolver();

  void resize(int horizon);
  // Starts from du = 0 (which must be feasible) and the working set in `solution.active`
  // (entries whose bound is not active at du = 0 are dropped).
  QpInfo solve(const QpProblem& problem, QpSolution& solution, const QpSettings& settings = {});

 private:
  struct Workspace;  // the Riccati recursion's stages and the EQP's solution (riccati_qp.cpp)
  std::unique_ptr<Workspace> workspace_;
};

}  // namespace coni::mpc
