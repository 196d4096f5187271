#include "coni/mpc/relative_model.hpp"

#include "coni/common/rotation.hpp"

namespace coni::mpc {
namespace {

// Third column of R(q) in a form quadratic in q: equal to R(q) e3 for unit q, and smooth
// (with simple derivatives) off the unit sphere, where RK4 stages evaluate it.
Eigen::Vector3d thrustDirection(const Eigen::Vector4d& q) {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  return {2.0 * (w * y + x * z), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z};
}

// fx X for the continuous Jacobian's structure: p_dot depends on v alone, v_dot on all, and
// q_dot on q alone. Less than half the products of a dense 10 x 10 multiply, exactly.
template <int Columns>
Eigen::Matrix<double, kStateSize, Columns> timesDynamicsJacobian(const StateJacobian& fx,
                                                                  const Eigen::Matrix<double, kStateSize, Columns>& X) {
  Eigen::Matrix<double, kStateSize, Columns> out;
  out.template topRows<3>() = X.template middleRows<3>(3);
  out.template middleRows<3>(3) = fx.block<3, 3>(3, 0).lazyProduct(X.template topRows<3>()) +
                                  fx.block<3, 3>(3, 3).lazyProduct(X.template middleRows<3>(3)) +
                                  fx.block<3, 4>(3, 6).lazyProduct(X.template bottomRows<4>());
  out.template bottomRows<4>() = fx.block<4, 4>(6, 6).lazyProduct(X.template bottomRows<4>());
  return out;
}

}  // namespace

StateVector RelativeState::toVector() const {
  StateVector x;
  x << p_N_m, v_N_mps, toWxyz(q_NB);
  return x;
}

RelativeState RelativeState::fromVector(const StateVector& x) {
  RelativeState state;
  state.p_N_m = x.segment<3>(0);
  state.v_N_mps = x.segment<3>(3);
  state.q_NB = fromWxyz(x.segment<4>(6)).normalized();
  return state;
}

FrameMotion frameAfter(const FrameMotion& frame, double dt_s) {
  FrameMotion later = frame;
  later.rate_N_radps += dt_s * frame.angular_accel_N_radps2;
  return later;
}

StateVector relativeDynamics(const StateVector& x, const InputVector& u, const FrameMotion& frame) {
  const Eigen::Vector3d p = x.segment<3>(0), v = x.segment<3>(3);
  const Eigen::Vector4d q = x.segment<4>(6);
  const Eigen::Vector3d& omega = frame.rate_N_radps;
  const Eigen::Vector3d& beta = frame.angular_accel_N_radps2;
  StateVector x_dot;
  x_dot.segment<3>(0) = v;
  // eq. v_dot_imu: Euler, Coriolis and centrifugal terms, thrust, minus the specific force.
  x_dot.segment<3>(3) = -beta.cross(p) - 2.0 * omega.cross(v) - omega.cross(omega.cross(p)) +
                        u(0) * thrustDirection(q) - frame.specific_force_N_mps2;
  // eq. rotdot: q_dot = 1/2 q (x) (0, w) - 1/2 (0, Omega) (x) q.
  const Eigen::Vector4d body_rate(0.0, u(1), u(2), u(3));
  const Eigen::Vector4d frame_rate(0.0, omega.x(), omega.y(), omega.z());
  x_dot.segment<4>(6) = 0.5 * (quaternionRightMatrix(body_rate) - quaternionLeftMatrix(frame_rate)) * q;
  return x_dot;
}

void relativeDynamicsJacobians(const StateVector& x, const InputVector& u, const FrameMotion& frame,
                               StateJacobian& df_dx, InputJacobian& df_du) {
  const Eigen::Vector4d q = x.segment<4>(6);
  const double w = q(0), qx = q(1), qy = q(2), qz = q(3);
  const Eigen::Matrix3d omega_skew = skew(frame.rate_N_radps);
  df_dx.setZero();
  df_du.setZero();
  df_dx.block<3, 3>(0, 3).setIdentity();
  df_dx.block<3, 3>(3, 0) = -skew(frame.angular_accel_N_radps2) - omega_skew * omega_skew;
  df_dx.block<3, 3>(3, 3) = -2.0 * omega_skew;
  Eigen::Matrix<double, 3, 4> direction_dq;  // d thrustDirection / d(w, x, y, z)
  direction_dq << 2.0 * qy, 2.0 * qz, 2.0 * w, 2.0 * qx,
                 -2.0 * qx, -2.0 * w, 2.0 * qz, 2.0 * qy,
                  2.0 * w, -2.0 * qx, -2.0 * qy, 2.0 * qz;
  df_dx.block<3, 4>(3, 6) = u(0) * direction_dq;
  const Eigen::Vector4d body_rate(0.0, u(1), u(2), u(3));
  const Eigen::Vector4d frame_rate(0.0, frame.rate_N_radps.x(), frame.rate_N_radps.y(), frame.rate_N_radps.z());
  df_dx.block<4, 4>(6, 6) = 0.5 * (quaternionRightMatrix(body_rate) - quaternionLeftMatrix(frame_rate));
  df_du.block<3, 1>(3, 0) = thrustDirection(q);
  df_du.block<4, 3>(6, 1) = 0.5 * quaternionLeftMatrix(q).rightCols<3>();
}

StateVector discreteStep(const StateVector& x, const InputVector& u, const FrameMotion& frame, double step_s,
                         int substeps, StateJacobian* A, InputJacobian* B) {
  const double h = step_s / substeps;
  const bool with_jacobians = A != nullptr || B != nullptr;
  StateVector state = x;
  StateJacobian total_A = StateJacobian::Identity();
  InputJacobian total_B = InputJacobian::Zero();
  FrameMotion start = frame;
  for (int s = 0; s < substeps; ++s) {
    const FrameMotion middle = frameAfter(start, 0.5 * h), end = frameAfter(start, h);
    if (!with_jacobians) {
      state = rk4Step(state, u, h, [&](double tau) { return tau == 0.0 ? start : (tau < h ? middle : end); });
    } else {
      // k_i = f(x + c_i h k_{i-1}); dk_i = F_x (I + c_i h dk_{i-1}/dx) and likewise for u.
      // lazyProduct: for these small fixed sizes a plain loop beats the blocked GEMM kernel;
      // timesDynamicsJacobian also skips the Jacobian's zero blocks.
      StateJacobian fx;
      InputJacobian fu;
      const StateVector x1 = state;
      relativeDynamicsJacobians(x1, u, start, fx, fu);
      const StateVector k1 = relativeDynamics(x1, u, start);
      const StateJacobian K1x = fx;
      const InputJacobian K1u = fu;

      const StateVector x2 = state + 0.5 * h * k1;
      relativeDynamicsJacobians(x2, u, middle, fx, fu);
      const StateVector k2 = relativeDynamics(x2, u, middle);
      const StateJacobian K2x = fx + 0.5 * h * timesDynamicsJacobian(fx, K1x);
      const InputJacobian K2u = fu + 0.5 * h * timesDynamicsJacobian(fx, K1u);

      const StateVector x3 = state + 0.5 * h * k2;
      relativeDynamicsJacobians(x3, u, middle, fx, fu);
      const StateVector k3 = relativeDynamics(x3, u, middle);
      const StateJacobian K3x = fx + 0.5 * h * timesDynamicsJacobian(fx, K2x);
      const InputJacobian K3u = fu + 0.5 * h * timesDynamicsJacobian(fx, K2u);

      const StateVector x4 = state + h * k3;
      relativeDynamicsJacobians(x4, u, end, fx, fu);
      const StateVector k4 = relativeDynamics(x4, u, end);
      const StateJacobian K4x = fx + h * timesDynamicsJacobian(fx, K3x);
      const InputJacobian K4u = fu + h * timesDynamicsJacobian(fx, K3u);

      state += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      const StateJacobian step_A = StateJacobian::Identity() + (h / 6.0) * (K1x + 2.0 * K2x + 2.0 * K3x + K4x);
      const InputJacobian step_B = (h / 6.0) * (K1u + 2.0 * K2u + 2.0 * K3u + K4u);
      if (s == 0) {  // one substep: the products with the identity and zero are skipped
        total_A = step_A;
        total_B = step_B;
      } else {
        total_B = (step_A.lazyProduct(total_B) + step_B).eval();  // lazy products alias: evaluate first
        total_A = step_A.lazyProduct(total_A).eval();
      }
    }
    start = end;
  }
  if (A) *A = total_A;
  if (B) *B = total_B;
  return state;
}

}  // namespace coni::mpc
