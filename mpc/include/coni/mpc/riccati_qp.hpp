#pragma once
// The structured QP of one Gauss-Newton SQP iteration of the optimal control problem, in
// deviations (dx, du) from the linearisation point, and its solver: an active-set method on
// the input bounds whose every iteration is one Riccati recursion, O(N).
//
//   min  sum_k 1/2 dx'Q dx + q'dx + 1/2 du'R du + r'du  +  1/2 dx_N'Q_N dx_N + q_N'dx_N
//   s.t. dx_0 = given,  dx_{k+1} = A_k dx_k + B_k du_k + d_k,  lower_k <= du_k <= upper_k
//
// The default method is a primal-dual active set (Hintermueller, Ito and Kunisch; block
// principal pivoting for box constraints): the equality-constrained QP (EQP) of the working
// set, then the whole set updated at once from the primal violations of the free inputs and
// the multipliers' signs of the fixed ones; from a warm start a handful of iterations. It
// is safeguarded: when the count of violations stops falling, one entry changes an
// iteration (Murty's least-index rule) until the count reaches a new least; after a budget
// of those, the primal active-set method (one bound in or out an iteration, finite) takes
// over from the best iterate projected onto the bounds. The primal method alone is kept as
// QpMethod::kPrimalActiveSet.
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

enum class QpMethod {
  kPrimalDualActiveSet,  // the whole working set updated each iteration, safeguarded (above)
  kPrimalActiveSet,      // one bound in or out each iteration, from du = 0 (which must be feasible)
};

struct QpSettings {
  QpMethod method = QpMethod::kPrimalDualActiveSet;
  // Iterations (one Riccati recursion each) before kMaxIterations, both methods together.
  // Warm-started from the last step's working set, the controller's QPs take one to a few;
  // 100 leaves room for the primal fallback from a poor start.
  int max_iterations = 100;
  // kPrimalDualActiveSet: iterations in a row without a new least count of KKT violations
  // (free inputs beyond a bound, fixed ones with a wrong-signed multiplier) before the
  // update changes one entry an iteration (a stall). The primal-dual update can cycle on a
  // general QP; a count that falls every few iterations cannot.
  int stall_iterations = 6;
  // kPrimalDualActiveSet, after a stall: iterations of Murty's least-index rule (only the
  // first violation in stage order changes; the whole update again at a new least count)
  // before the primal method takes over from the best iterate's projection (0: at the stall).
  // The rule does not cycle where the whole update does, and each of its recursions runs
  // only from the changed stage down. The default leaves the primal method to a larger
  // max_iterations: on the saturated flights it needed more iterations than the rule.
  int least_index_iterations = 100;
  // kPrimalActiveSet: a warm-start working-set entry is kept only if its bound is this close
  // to du = 0, where the method starts (it must hold there); the shifted plan's inputs sit
  // on their bounds to round-off.
  double warm_start_bound_tolerance = 1e-12;
  // A working-set multiplier counts as wrong-signed, and its bound leaves the set, only
  // beyond this: round-off in a multiplier of an active bound must not make the method
  // cycle between two working sets. (A free input enters the set at any violation, so that
  // the solution is feasible exactly.)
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
  int iterations = 0;          // Riccati recursions (EQP solves), both methods together
  int least_index_iterations = 0;  // of them, kPrimalDualActiveSet's after a stall, one change each
  int primal_iterations = 0;   // of them, the primal active-set method's (kPrimalDualActiveSet: after the least-index rule)
  // Riccati stage steps, both methods together: an iteration redoes the recursion only from
  // the last stage whose working set changed down to stage 0, so this over the horizon is the
  // solve's work in full recursions (an unconstrained solve: horizon, one recursion).
  int riccati_stages = 0;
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
  // Starts from the working set in `solution.active`. kPrimalDualActiveSet takes it as the
  // first guess (entries on a bound of kQpInfinity are dropped) and needs no feasible
  // point; kPrimalActiveSet starts from du = 0, which must be feasible, and drops the
  // entries whose bound is not active there. With kMaxIterations in the primal-dual phase
  // the solution is the last EQP's (its working set in `active`), which may leave a bound.
  QpInfo solve(const QpProblem& problem, QpSolution& solution, const QpSettings& settings = {});

 private:
  struct Workspace;  // the Riccati recursion's stages and the EQP's solution (riccati_qp.cpp)
  std::unique_ptr<Workspace> workspace_;
};

}  // namespace coni::mpc
