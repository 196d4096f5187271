#pragma once
// The controller's kernels as they were before they were made fast (dense products, a
// general LLT, the cost-to-go of the affine policy), kept verbatim for tests only: the fast
// kernels in mpc/ must give the same plans, commands and costs to round-off.
#include <vector>

#include "coni/mpc/controller.hpp"

namespace coni::mpc::plain {

// discreteStep with the RK4 sensitivities propagated by dense products.
StateVector discreteStep(const StateVector& x, const InputVector& u, const FrameMotion& frame, double step_s,
                         int substeps, StateJacobian* A = nullptr, InputJacobian* B = nullptr);

// stateResidual through the 4 x 4 quaternion matrix.
void stateResidual(const StateVector& x, const StageReference& reference, ResidualVector& r, ResidualJacobian* J);

// OptimalControlProblem::linearise with dense J'WJ products and the plain discreteStep.
void linearise(const OptimalControlProblem& ocp, const Plan& trajectory, const std::vector<StageReference>& references,
               const StateVector& x0, QpProblem& qp);

// The Riccati active-set solver with the dense recursion.
class RiccatiQpSolver {
 public:
  void resize(int horizon);
  QpStatus solve(const QpProblem& problem, QpSolution& solution, int max_iterations, int& iterations);

 private:
  void solveWithWorkingSet(const QpProblem& problem, const std::vector<BoundSet>& active);
  std::vector<StateMatrix> P_;
  std::vector<StateVector> p_;
  std::vector<FeedbackMatrix> K_;
  std::vector<InputVector> k_;
  std::vector<StateVector> eqp_dx_, eqp_costate_;
  std::vector<InputVector> eqp_du_;
};

// The controller (solvers rti and sqp) on the plain kernels.
class Controller {
 public:
  explicit Controller(const ControllerConfig& config);
  int horizon() const { return ocp_.horizon(); }
  Command step(double t_s, const RelativeState& estimate, const FrameMotion& imu,
               const std::vector<StageReference>& references, SolveInfo& info) noexcept;
  const Plan& plan() const { return plan_; }

 private:
  void prepare(double t_s, const FrameMotion& imu, const std::vector<StageReference>& references);
  Command feedback(const RelativeState& estimate, SolveInfo& info);
  void initialise(const StateVector& x0, const std::vector<StageReference>& references);
  void shift(double elapsed_s);
  Command fallback(double t_s, SolveInfo& info, SolveStatus status);
  Command finish(const InputVector& u) const;

  OptimalControlProblem ocp_;
  QpProblem qp_;
  RiccatiQpSolver qp_solver_;
  QpSolution qp_solution_;
  Plan plan_, good_plan_;
  const std::vector<StageReference>* references_ = nullptr;
  bool have_plan_ = false, have_good_ = false, prepared_ = false;
  double plan_time_s_ = 0.0, good_time_s_ = 0.0, step_time_s_ = 0.0;
};

}  // namespace coni::mpc::plain
