#pragma once
// CoNi-MPC's optimal control problem (the paper's eq. of the discretised problem): multiple
// shooting over N stages of the relative model, a least-squares tracking cost, input bounds.
//
//   min  sum_k ||r(x_k) ||^2_W + ||u_k - u_ref,k||^2_R  +  ||r(x_N)||^2_{W_N}  [+ sum_k w_b max(0, |v_z,k| - b)^2]
//   r(x) = [p - p_ref, v - v_ref, e_q],  e_q = 2 vec(q_ref^-1 (x) q), sign-fixed (docs/controller.md)
#include <vector>

#include "coni/mpc/controller_config.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/mpc/riccati_qp.hpp"

namespace coni::mpc {

// The reference at one shooting node.
struct StageReference {
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_N_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
  InputVector u = Command{}.toVector();  // hover unless feed-forward
};

// A candidate solution: N + 1 states, N inputs.
struct Plan {
  std::vector<StateVector> x;
  std::vector<InputVector> u;
  void resize(int horizon);
};

using ResidualVector = Eigen::Matrix<double, 9, 1>;
using ResidualJacobian = Eigen::Matrix<double, 9, kStateSize>;

// The state residual r(x) and its Jacobian (the sign of e_q held fixed).
void stateResidual(const StateVector& x, const StageReference& reference, ResidualVector& r, ResidualJacobian* J);

class OptimalControlProblem {
 public:
  explicit OptimalControlProblem(const ControllerConfig& config);
  int horizon() const { return N_; }
  const ControllerConfig& config() const { return config_; }

  // Frame motion over the horizon from the IMU: f held, Omega_k = Omega + beta min(t_k, h_b)
  // with h_b = beta_hold_s. A part b_W of f's correction that is fixed in W (the estimator's
  // W-fixed bias, already taken off imu's f) turns with W: f_k = f + b_W - exp(-[theta_k]x) b_W,
  // theta_k the integral of Omega to t_k.
  void setFrame(const FrameMotion& imu, const Eigen::Vector3d& world_fixed_N_mps2 = Eigen::Vector3d::Zero());
  const FrameMotion& frame(int k) const { return frames_[k]; }

  // The objective at a trajectory (its x need not satisfy the dynamics).
  double cost(const Plan& trajectory, const std::vector<StageReference>& references) const;
  // Gauss-Newton QP at `trajectory` with the initial state `x0`.
  void linearise(const Plan& trajectory, const std::vector<StageReference>& references, const StateVector& x0,
                 QpProblem& qp) const;
  // max over k of |f(x_k, u_k) - x_{k+1}| and |x_0 - x0|.
  double dynamicsResidual(const Plan& trajectory, const StateVector& x0) const;

 private:
  ControllerConfig config_;
  int N_;
  std::vector<FrameMotion> frames_;
};

}  // namespace coni::mpc
