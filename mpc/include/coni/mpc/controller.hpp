#pragma once
// The CoNi-MPC controller: each control step takes the newest relative estimate and target
// IMU and returns the command (T, w). Solvers (SolverKind): rti (Gauss-Newton SQP real-time
// iteration: one structured QP a step, warm-started by shifting the last solution;
// preparation then feedback), sqp (the same SQP iterated to convergence) and ipopt (the
// whole NLP, as the reference optimum). A step never throws and never returns a non-finite
// command: on any failure it applies the shifted last good solution, or hover, and says so
// in its info.
#include <vector>

#include "coni/mpc/ocp.hpp"
#include "coni/mpc/riccati_qp.hpp"
#include "coni/mpc/solver_kind.hpp"

namespace coni::mpc {

enum class SolveStatus {
  kSolved,         // rti: the QP solved; sqp, ipopt: converged
  kMaxIterations,  // sqp, ipopt: stopped at the iteration cap (its iterate is applied)
  kQpFailed,       // the QP hit its iteration cap or failed: fallback
  kNonFinite,      // a non-finite value appeared in the solution: fallback
  kInvalidInput,   // a non-finite estimate, IMU or reference: fallback
  kSolverFailed,   // ipopt failed, or an internal error: fallback
  kCount           // not a status: how many there are, for arrays indexed by status
};
inline constexpr int kSolveStatusCount = static_cast<int>(SolveStatus::kCount);
const char* solveStatusName(SolveStatus status);

// step() times its two phases: preparation, what runs before the newest x0 is needed (the
// input checks, the shift and the QP's build), and feedback, what runs after it arrives (the
// QP and its step, or the fallback): the real-time iteration's latency from x0 to command.
struct SolveInfo {
  SolveStatus status = SolveStatus::kSolved;
  bool fallback = false;       // the command is not this step's solution
  int sqp_iterations = 0;
  int qp_iterations = 0;       // active-set iterations, summed over SQP iterations
  double cost = 0.0;           // the objective of the plan
  double step_norm = 0.0;      // max |du|, |dx| of the last SQP step
  double gap_norm = 0.0;       // max multiple-shooting gap |f(x_k, u_k) - x_k+1| where the last QP was built
                               // (ipopt: at its solution)
  double preparation_time_us = 0.0;  // wall time of the preparation (0 when the inputs were refused)
  double feedback_time_us = 0.0;     // wall time of the feedback
  double time_us = 0.0;              // wall time of the step: the two together
};

// The Ipopt backend (ocp_ipopt.cpp): solves the whole NLP from `guess`; returns false when
// Ipopt fails. Exposed for the SQP-against-Ipopt test.
bool solveWithIpopt(const OptimalControlProblem& ocp, const std::vector<StageReference>& references,
                    const StateVector& x0, Plan& guess_and_solution, int& iterations, double tolerance = 1e-10);

class Controller {
 public:
  explicit Controller(const ControllerConfig& config);  // throws InputError for an invalid config
  int horizon() const { return ocp_.horizon(); }
  const ControllerConfig& config() const { return ocp_.config(); }

  // The step at time t_s: `references` holds N + 1 stage references at t_s + k step_s.
  // world_fixed_N_mps2: the part of imu's f correction fixed in W, turned over the horizon (setFrame).
  Command step(double t_s, const RelativeState& estimate, const FrameMotion& imu,
               const std::vector<StageReference>& references, SolveInfo& info,
               const Eigen::Vector3d& world_fixed_N_mps2 = Eigen::Vector3d::Zero()) noexcept;

  // Split as the real-time iteration does: prepare() linearises at the shifted plan before
  // the estimate is known; feedback() solves the QP once it is. step() calls both and times
  // them (SolveInfo); called apart, they are not timed.
  void prepare(double t_s, const FrameMotion& imu, const std::vector<StageReference>& references,
               const Eigen::Vector3d& world_fixed_N_mps2 = Eigen::Vector3d::Zero());
  Command feedback(const RelativeState& estimate, SolveInfo& info);

  const Plan& plan() const { return plan_; }
  void reset() { have_plan_ = have_good_ = false; }

 private:
  void initialise(const StateVector& x0, const std::vector<StageReference>& references);
  void shift(double elapsed_s);
  Command fallback(double t_s, SolveInfo& info, SolveStatus status);
  Command finish(const InputVector& u) const;

  OptimalControlProblem ocp_;
  SolverKind solver_;
  QpProblem qp_;
  QpSettings qp_settings_;
  RiccatiQpSolver qp_solver_;
  QpSolution qp_solution_;
  Plan plan_, good_plan_;
  const std::vector<StageReference>* references_ = nullptr;
  bool have_plan_ = false, have_good_ = false, prepared_ = false;
  double plan_time_s_ = 0.0, good_time_s_ = 0.0, step_time_s_ = 0.0;
};

}  // namespace coni::mpc
