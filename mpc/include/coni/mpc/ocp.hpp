#pragma once
// CoNi-MPC's optimal control problem (the paper's eq. of the discretised problem): multiple
// shooting over N stages of the relative model, a least-squares tracking cost, input bounds.
//
//   min  sum_k ||r(x_k) ||^2_W + ||u_k - u_ref,k||^2_R  +  ||r(x_N)||^2_{W_N}  [+ sum_k w_b max(0, |v_z,k| - b)^2]
//   r(x) = [p - p_ref, v - v_ref, e_q],  e_q = 2 vec(q_ref^-1 (x) q), sign-fixed (docs/controller.md)
#include <limits>
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/mpc/riccati_qp.hpp"

namespace coni::mpc {

struct WeightsConfig {
  Eigen::Vector3d position{500.0, 500.0, 500.0};  // on p - p_ref (1/m^2)
  Eigen::Vector3d velocity{10.0, 10.0, 10.0};     // on v - v_ref
  Eigen::Vector3d attitude{50.0, 50.0, 50.0};     // on the attitude error e_q
  double thrust = 1.0;                            // on T - T_ref
  double rate_xy = 10.0;                          // on wx, wy
  double rate_z = 10.0;                           // on wz
  double terminal_scale = 1.0;                    // Q_N = scale * Q
  void visit(ConfigVisitor& v);
  void validate() const;
};

// The authors' |v_z| <= b state bound, soft: a one-sided penalty w max(0, |v_z| - b)^2 at
// every node, one more least-squares residual, so that the Gauss-Newton structure stays (it
// adds to Q and q on v_z alone, where the bound is exceeded).
struct VerticalSpeedBoundConfig {
  bool enabled = false;
  double max_mps = 1.0;    // b, in [0.05, 20] m/s
  double weight = 1e5;     // w, in [1e-3, 1e7] (s^2/m^2): against the position's 500, a 3 m step down held 5 % over b
  void visit(ConfigVisitor& v);
  void validate() const;
};

struct ControllerConfig {
  std::string solver = "rti";        // a name in kSolverKindNames (solver_kind.hpp)
  double horizon_s = 2.0;
  double step_s = 0.1;
  int substeps = 1;                  // RK4 steps per shooting interval
  WeightsConfig weights;
  // Input bounds: in a flight, the modelled vehicle's limits (onboard::mpcOnVehicle; not YAML
  // keys); these are the paper's, for the MPC on its own.
  double thrust_min_mps2 = 2.0;
  double thrust_max_mps2 = 20.0;
  double rate_max_xy_radps = 3.14;
  double rate_max_z_radps = 3.14;
  // How long the horizon follows the frame's beta: Omega(t) = Omega + beta min(t, hold), then
  // held. Infinite: the paper's beta held over the whole horizon. In a flight it is the
  // controller's beta.hold_s (onboard::mpcOnVehicle; not an MPC key).
  double beta_hold_s = std::numeric_limits<double>::infinity();
  bool feedforward = false;          // u_ref from the reference's flatness T, w instead of hover
  VerticalSpeedBoundConfig vz_bound;
  int qp_max_iterations = QpSettings{}.max_iterations;  // active-set iterations per QP
  int sqp_max_iterations = 50;       // solver sqp
  double sqp_tolerance = 1e-9;       // solver sqp: max |du|, |dx| of a step
  void visit(ConfigVisitor& v);
  void validate() const;
  int horizon() const;               // N = horizon_s / step_s
  InputVector lowerBound() const { return {thrust_min_mps2, -rate_max_xy_radps, -rate_max_xy_radps, -rate_max_z_radps}; }
  InputVector upperBound() const { return {thrust_max_mps2, rate_max_xy_radps, rate_max_xy_radps, rate_max_z_radps}; }
};

// The reference at one shooting node.
struct StageReference {
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_N_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
  InputVector u = Command{}.toVector();  // hover unless feed-forward
};

// A candidate solution: N + 1 states, N inputs.
struct Trajectory {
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
  double cost(const Trajectory& trajectory, const std::vector<StageReference>& references) const;
  // Gauss-Newton QP at `trajectory` with the initial state `x0`.
  void linearise(const Trajectory& trajectory, const std::vector<StageReference>& references, const StateVector& x0,
                 QpProblem& qp) const;
  // max over k of |f(x_k, u_k) - x_{k+1}| and |x_0 - x0|.
  double dynamicsResidual(const Trajectory& trajectory, const StateVector& x0) const;

 private:
  ControllerConfig config_;
  int N_;
  std::vector<FrameMotion> frames_;
};

}  // namespace coni::mpc
