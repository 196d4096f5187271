#pragma once
// The quadrotor in the target's non-inertial frame N (paper eqs. pdot, v_dot_imu, rotdot).
// State x = [p_N (m), v_N (m/s), q_NB (w, x, y, z)], input u = [T (m/s^2), w_B (rad/s)].
// The paper's f, Omega, beta are carried as a per-stage FrameMotion rather than as states:
// the same mathematics with 10 states instead of 19 (see docs/conventions.md).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/common/physics.hpp"

namespace coni::mpc {

inline constexpr int kStateSize = 10;
inline constexpr int kInputSize = 4;
using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using InputVector = Eigen::Matrix<double, kInputSize, 1>;
using StateJacobian = Eigen::Matrix<double, kStateSize, kStateSize>;
using InputJacobian = Eigen::Matrix<double, kStateSize, kInputSize>;

struct RelativeState {
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();    // quadrotor position relative to the target, in N
  Eigen::Vector3d v_N_mps = Eigen::Vector3d::Zero();  // dp/dt in N (not the rotated world velocity difference)
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();

  StateVector toVector() const;
  static RelativeState fromVector(const StateVector& x);  // normalises q
};

// The command of the high-level controller.
struct Command {
  double thrust_mps2 = kGravity_mps2;                      // mass-normalised collective thrust
  Eigen::Vector3d rate_B_radps = Eigen::Vector3d::Zero();  // body rates, in B

  InputVector toVector() const { return {thrust_mps2, rate_B_radps.x(), rate_B_radps.y(), rate_B_radps.z()}; }
};

// What the target IMU tells of frame N at one instant.
struct FrameMotion {
  Eigen::Vector3d specific_force_N_mps2{0.0, 0.0, kGravity_mps2};  // f = R_NW (a_N - g); 9.81 up at rest
  Eigen::Vector3d rate_N_radps = Eigen::Vector3d::Zero();          // Omega
  Eigen::Vector3d angular_accel_N_radps2 = Eigen::Vector3d::Zero(); // beta = dOmega/dt
  // Rotor drag the model knows, mass-normalised, in N: v_dot gains -D (v + Omega x p), the
  // drag of air at rest in W on the quadrotor's motion relative to it that the frame's
  // rotation makes; the rest of the air velocity (the target's own motion, the wind) is the
  // estimator's biases'. The caller holds D = R_NB diag(k_B) R_NB^T at one attitude; 0 = none.
  Eigen::Matrix3d drag_N_per_s = Eigen::Matrix3d::Zero();
};

// D = R_NB diag(k_B) R_NB^T: rotor drag coefficients in B (1/s) seen in N at attitude q_NB.
Eigen::Matrix3d rotorDragInN(const Eigen::Quaterniond& q_NB, const Eigen::Vector3d& k_B_per_s);

// The frame `dt_s` later under the paper's horizon assumption: f and beta constant,
// Omega = Omega_0 + beta dt.
FrameMotion frameAfter(const FrameMotion& frame, double dt_s);

// x_dot = f(x, u; f, Omega, beta).
StateVector relativeDynamics(const StateVector& x, const InputVector& u, const FrameMotion& frame);

// Analytic d(x_dot)/dx and d(x_dot)/du.
void relativeDynamicsJacobians(const StateVector& x, const InputVector& u, const FrameMotion& frame,
                               StateJacobian& df_dx, InputJacobian& df_du);

// One classic RK4 step of length h_s with u held, the frame given as a function of the
// time since the step's start: frame_at(0), frame_at(h/2), frame_at(h).
template <class FrameAt>
StateVector rk4Step(const StateVector& x, const InputVector& u, double h_s, FrameAt&& frame_at) {
  const FrameMotion start = frame_at(0.0), middle = frame_at(0.5 * h_s), end = frame_at(h_s);
  const StateVector k1 = relativeDynamics(x, u, start);
  const StateVector k2 = relativeDynamics(x + 0.5 * h_s * k1, u, middle);
  const StateVector k3 = relativeDynamics(x + 0.5 * h_s * k2, u, middle);
  const StateVector k4 = relativeDynamics(x + h_s * k3, u, end);
  return x + (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// The discrete map f_d of the optimal control problem: `substeps` RK4 steps over step_s,
// u held, the frame evolving by frameAfter(). With A and B, also d(x_next)/dx and
// d(x_next)/du, propagated exactly through the RK4 stages. Allocates nothing.
StateVector discreteStep(const StateVector& x, const InputVector& u, const FrameMotion& frame, double step_s,
                         int substeps, StateJacobian* A = nullptr, InputJacobian* B = nullptr);

}  // namespace coni::mpc
