// The whole CoNi-MPC NLP for Ipopt: states and inputs of every node as variables, the
// initial state and the multiple-shooting continuity as equality constraints with their
// exact sparse Jacobians (from the RK4 sensitivities), the input bounds as variable bounds.
// The Lagrangian's Hessian is approximated by L-BFGS.
#include <cmath>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "coni/mpc/controller.hpp"

namespace coni::mpc {
namespace {

// A variable bound of this size is none to Ipopt: beyond its nlp_upper_bound_inf (1e19).
constexpr double kIpoptInfinity = 2e19;

class OcpNlp final : public Ipopt::TNLP {
 public:
  OcpNlp(const OptimalControlProblem& ocp, const std::vector<StageReference>& references, const StateVector& x0,
         Plan& trajectory)
      : ocp_(ocp), references_(references), x0_(x0), trajectory_(trajectory), N_(ocp.horizon()) {
    scratch_.resize(N_);
  }

  bool solved = false;

  int stateIndex(int k) const { return kStateSize * k; }
  int inputIndex(int k) const { return kStateSize * (N_ + 1) + kInputSize * k; }

  void unpack(const double* z, Plan& t) const {
    for (int k = 0; k <= N_; ++k) t.x[k] = Eigen::Map<const StateVector>(z + stateIndex(k));
    for (int k = 0; k < N_; ++k) t.u[k] = Eigen::Map<const InputVector>(z + inputIndex(k));
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = kStateSize * (N_ + 1) + kInputSize * N_;
    m = kStateSize * (N_ + 1);
    nnz_jac_g = kStateSize + N_ * (kStateSize * kStateSize + kStateSize * kInputSize + kStateSize);
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) x_l[i] = -kIpoptInfinity, x_u[i] = kIpoptInfinity;
    const InputVector lower = ocp_.config().lowerBound(), upper = ocp_.config().upperBound();
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < kInputSize; ++j) x_l[inputIndex(k) + j] = lower(j), x_u[inputIndex(k) + j] = upper(j);
    for (int i = 0; i < m; ++i) g_l[i] = g_u[i] = 0.0;
    return true;
  }

  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* z, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (int k = 0; k <= N_; ++k) Eigen::Map<StateVector>(z + stateIndex(k)) = trajectory_.x[k];
    for (int k = 0; k < N_; ++k) Eigen::Map<InputVector>(z + inputIndex(k)) = trajectory_.u[k];
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Number& value) override {
    unpack(z, scratch_);
    value = ocp_.cost(scratch_, references_);
    return std::isfinite(value);
  }

  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* z, bool, Ipopt::Number* gradient) override {
    unpack(z, scratch_);
    // The cost is a sum of squares: its gradient is the Gauss-Newton QP's linear term.
    ocp_.linearise(scratch_, references_, x0_, qp_);
    Eigen::Map<Eigen::VectorXd>(gradient, n).setZero();
    for (int k = 0; k <= N_; ++k) Eigen::Map<StateVector>(gradient + stateIndex(k)) = qp_.stages[k].q;
    for (int k = 0; k < N_; ++k) Eigen::Map<InputVector>(gradient + inputIndex(k)) = qp_.stages[k].r;
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Index, Ipopt::Number* g) override {
    unpack(z, scratch_);
    const ControllerConfig& c = ocp_.config();
    Eigen::Map<StateVector> initial(g);
    initial = scratch_.x[0] - x0_;
    for (int k = 0; k < N_; ++k)
      Eigen::Map<StateVector>(g + kStateSize * (k + 1)) =
          scratch_.x[k + 1] - discreteStep(scratch_.x[k], scratch_.u[k], ocp_.frame(k), c.step_s, c.substeps);
    return true;
  }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* columns, Ipopt::Number* values) override {
    int e = 0;
    if (values == nullptr) {
      for (int i = 0; i < kStateSize; ++i) rows[e] = i, columns[e++] = stateIndex(0) + i;
      for (int k = 0; k < N_; ++k) {
        const int row = kStateSize * (k + 1);
        for (int i = 0; i < kStateSize; ++i) rows[e] = row + i, columns[e++] = stateIndex(k + 1) + i;
        for (int i = 0; i < kStateSize; ++i)
          for (int j = 0; j < kStateSize; ++j) rows[e] = row + i, columns[e++] = stateIndex(k) + j;
        for (int i = 0; i < kStateSize; ++i)
          for (int j = 0; j < kInputSize; ++j) rows[e] = row + i, columns[e++] = inputIndex(k) + j;
      }
      return true;
    }
    unpack(z, scratch_);
    const ControllerConfig& c = ocp_.config();
    for (int i = 0; i < kStateSize; ++i) values[e++] = 1.0;
    StateJacobian A;
    InputJacobian B;
    for (int k = 0; k < N_; ++k) {
      discreteStep(scratch_.x[k], scratch_.u[k], ocp_.frame(k), c.step_s, c.substeps, &A, &B);
      for (int i = 0; i < kStateSize; ++i) values[e++] = 1.0;
      for (int i = 0; i < kStateSize; ++i)
        for (int j = 0; j < kStateSize; ++j) values[e++] = -A(i, j);
      for (int i = 0; i < kStateSize; ++i)
        for (int j = 0; j < kInputSize; ++j) values[e++] = -B(i, j);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number* z, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solved = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    if (solved) unpack(z, trajectory_);
  }

 private:
  const OptimalControlProblem& ocp_;
  const std::vector<StageReference>& references_;
  StateVector x0_;
  Plan& trajectory_;
  int N_;
  Plan scratch_;
  QpProblem qp_;
};

}  // namespace

bool solveWithIpopt(const OptimalControlProblem& ocp, const std::vector<StageReference>& references, const StateVector& x0,
                    Plan& trajectory, int& iterations, double tolerance) {
  Ipopt::SmartPtr<OcpNlp> nlp = new OcpNlp(ocp, references, x0, trajectory);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetIntegerValue("limited_memory_max_history", 50);
  app->Options()->SetNumericValue("tol", tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", tolerance);
  app->Options()->SetIntegerValue("max_iter", 3000);
  // An empty file name: Ipopt reads no ipopt.opt from the working folder (the default would),
  // so a flight does not depend on the folder it runs in.
  if (app->Initialize("") != Ipopt::Solve_Succeeded) return false;
  app->OptimizeTNLP(nlp);
  iterations = Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  return nlp->solved;
}

}  // namespace coni::mpc
