#include "coni/mpc/relative_model.hpp"

#include "coni/common/rotation.hpp"
#include "small_kernels.hpp"

namespace coni::mpc {
namespace {

// Third column of R(q) in a form quadratic in q: equal to R(q) e3 for unit q, and smooth
// (with simple derivatives) off the unit sphere, where RK4 stages evaluate it.
Eigen::Vector3d thrustDirection(const Eigen::Vector4d& q) {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  return {2.0 * (w * y + x * z), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z};
}

using namespace kernels;

// The RK4 sensitivities are kept row by row: row r of [d x / d x0 | d x / d u | padding],
// 16 wide so that each row is four AVX vectors.
constexpr int kWidth = 16;
constexpr int kInputColumn = kStateSize;  // column of dT; dw follow
using Rows = double[kStateSize][kWidth];

// The nonzero blocks of the continuous Jacobian at one RK4 stage: p_dot depends on v alone
// (identity), v_dot on p, v, q and T, q_dot on q and w alone.
struct StageJacobian {
  double v_p[3][3];  // -[beta]x - [Omega]x^2
  double v_v[3][3];  // -2 [Omega]x
  double v_q[3][4];  // T d(R e3)/dq
  double v_T[3];     // R(q) e3
  double q_q[4][4];  // 1/2 (right(0, w) - left(0, Omega)); its diagonal is zero
  double q_w[4][3];  // 1/2 left(q), its last three columns
};

CONI_INLINE void stageJacobian(const StateVector& x, const InputVector& u, const FrameMotion& frame, StageJacobian& J) {
  const double w = x(6), qx = x(7), qy = x(8), qz = x(9), T = u(0);
  const double ox = frame.rate_N_radps.x(), oy = frame.rate_N_radps.y(), oz = frame.rate_N_radps.z();
  const double bx = frame.angular_accel_N_radps2.x(), by = frame.angular_accel_N_radps2.y(), bz = frame.angular_accel_N_radps2.z();
  const double o[3] = {ox, oy, oz}, o2 = ox * ox + oy * oy + oz * oz;
  // [Omega]x^2 = Omega Omega' - |Omega|^2 I.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) J.v_p[r][c] = -(o[r] * o[c] - (r == c ? o2 : 0.0));
  J.v_p[0][1] += bz, J.v_p[0][2] -= by, J.v_p[1][0] -= bz, J.v_p[1][2] += bx, J.v_p[2][0] += by, J.v_p[2][1] -= bx;
  J.v_v[0][0] = 0.0, J.v_v[0][1] = 2.0 * oz, J.v_v[0][2] = -2.0 * oy;
  J.v_v[1][0] = -2.0 * oz, J.v_v[1][1] = 0.0, J.v_v[1][2] = 2.0 * ox;
  J.v_v[2][0] = 2.0 * oy, J.v_v[2][1] = -2.0 * ox, J.v_v[2][2] = 0.0;
  const double dq[3][4] = {{2.0 * qy, 2.0 * qz, 2.0 * w, 2.0 * qx},
                           {-2.0 * qx, -2.0 * w, 2.0 * qz, 2.0 * qy},
                           {2.0 * w, -2.0 * qx, -2.0 * qy, 2.0 * qz}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) J.v_q[r][c] = T * dq[r][c];
  J.v_T[0] = 2.0 * (w * qy + qx * qz);
  J.v_T[1] = 2.0 * (qy * qz - w * qx);
  J.v_T[2] = w * w - qx * qx - qy * qy + qz * qz;
  const double a = u(1), b = u(2), c = u(3);
  const double q_q[4][4] = {{0.0, -a + ox, -b + oy, -c + oz},
                            {a - ox, 0.0, c + oz, -b - oy},
                            {b - oy, -c - oz, 0.0, a + ox},
                            {c - oz, b + oy, -a - ox, 0.0}};
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) J.q_q[r][k] = 0.5 * q_q[r][k];
  const double q_w[4][3] = {{-qx, -qy, -qz}, {w, -qz, qy}, {qz, w, -qx}, {-qy, qx, w}};
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 3; ++k) J.q_w[r][k] = 0.5 * q_w[r][k];
}

// K = [df/dx | df/du] as rows.
CONI_INLINE void denseJacobian(const StageJacobian& J, Rows& K) {
  for (int r = 0; r < kStateSize; ++r) zero<kWidth>(K[r]);
  for (int r = 0; r < 3; ++r) {
    K[r][3 + r] = 1.0;
    for (int c = 0; c < 3; ++c) K[3 + r][c] = J.v_p[r][c], K[3 + r][3 + c] = J.v_v[r][c];
    for (int c = 0; c < 4; ++c) K[3 + r][6 + c] = J.v_q[r][c];
    K[3 + r][kInputColumn] = J.v_T[r];
  }
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) K[6 + r][6 + c] = J.q_q[r][c];
    for (int c = 0; c < 3; ++c) K[6 + r][kInputColumn + 1 + c] = J.q_w[r][c];
  }
}

// K = df/dx Y + [0 | df/du], row by row, with the blocks' structure (rows of q_dot have
// zeros in their first four columns); each row of K goes straight into the weighted sum
// of the stages and into the next stage point Y_next = [I 0] + c K.
template <bool kNext>
CONI_INLINE void stageRows(const StageJacobian& J, const Rows& Y, double weight, double c, Rows& sum, Rows& Y_next) {
  // Rows stay in registers until stored: no narrow store is read back wide (a stall).
  auto finish = [&](int r, const v4* row) {
    for (int v = 0; v < 4; ++v) store(sum[r] + 4 * v, load(sum[r] + 4 * v) + broadcast(weight) * row[v]);
    if (kNext) {
      for (int v = 0; v < 4; ++v) {
        v4 next = broadcast(c) * row[v];
        if (v == r / 4) next += unit(r % 4);
        store(Y_next[r] + 4 * v, next);
      }
    }
  };
  for (int r = 0; r < 3; ++r) {  // p_dot = v
    v4 row[4];
    for (int v = 0; v < 4; ++v) row[v] = load(Y[3 + r] + 4 * v);
    finish(r, row);
  }
  for (int r = 0; r < 3; ++r) {  // v_dot; the q rows of Y are zero in their first four columns
    const double coefficients[kStateSize] = {J.v_p[r][0], J.v_p[r][1], J.v_p[r][2], J.v_v[r][0], J.v_v[r][1],
                                             J.v_v[r][2], J.v_q[r][0], J.v_q[r][1], J.v_q[r][2], J.v_q[r][3]};
    v4 row[4] = {};
    accumulate<4, 6>(row, coefficients, 1, Y[0], kWidth);
    accumulate<3, 4>(row + 1, coefficients + 6, 1, Y[6] + 4, kWidth);
    row[2] += broadcast(J.v_T[r]) * unit(2);  // column 10: dT
    finish(3 + r, row);
  }
  for (int r = 0; r < 4; ++r) {  // q_dot
    v4 row[4] = {};
    accumulate<3, 4>(row + 1, J.q_q[r], 1, Y[6] + 4, kWidth);
    row[2] += broadcast(J.q_w[r][0]) * unit(3);  // columns 11-13: dw
    row[3] += broadcast(J.q_w[r][1]) * unit(0) + broadcast(J.q_w[r][2]) * unit(1);
    finish(6 + r, row);
  }
}

// The four RK4 stage points and the next state, exactly as rk4Step computes them (this
// function is not a clone: the state is bit for bit the one discreteStep gives without
// Jacobians).
__attribute__((noinline)) void rk4Points(const StateVector& x, const InputVector& u, double h, const FrameMotion& start,
                                         const FrameMotion& middle, const FrameMotion& end, StateVector* points,
                                         StateVector& next) {
  points[0] = x;
  const StateVector k1 = relativeDynamics(x, u, start);
  points[1] = x + 0.5 * h * k1;
  const StateVector k2 = relativeDynamics(points[1], u, middle);
  points[2] = x + 0.5 * h * k2;
  const StateVector k3 = relativeDynamics(points[2], u, middle);
  points[3] = x + h * k3;
  const StateVector k4 = relativeDynamics(points[3], u, end);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// One RK4 step's sensitivities: K_i = F_i ([I 0] + c_i h K_{i-1}) + [0 G_i], and
// [A B] = [I 0] + h/6 (K_1 + 2 K_2 + 2 K_3 + K_4), as rows.
CONI_INLINE void rk4SensitivitiesBody(const StateVector* points, const InputVector& u, double h, const FrameMotion& start,
                                      const FrameMotion& middle, const FrameMotion& end, Rows& step) {
  alignas(32) Rows K, Y[2], sum;
  StageJacobian J, J_next;
  stageJacobian(points[0], u, start, J);
  denseJacobian(J, K);
  stageJacobian(points[1], u, middle, J_next);  // meanwhile K's scalar stores retire
  for (int r = 0; r < kStateSize; ++r) {
    for (int v = 0; v < 4; ++v) {
      const v4 k = load(K[r] + 4 * v);
      store(sum[r] + 4 * v, k);
      v4 y = broadcast(0.5 * h) * k;
      if (v == r / 4) y += unit(r % 4);
      store(Y[0][r] + 4 * v, y);
    }
  }
  stageRows<true>(J_next, Y[0], 2.0, 0.5 * h, sum, Y[1]);
  stageJacobian(points[2], u, middle, J);
  stageRows<true>(J, Y[1], 2.0, h, sum, Y[0]);
  stageJacobian(points[3], u, end, J);
  stageRows<false>(J, Y[0], 1.0, 0.0, sum, Y[1]);
  for (int r = 0; r < kStateSize; ++r) {  // [A B] = [I 0] + h/6 sum
    for (int v = 0; v < 4; ++v) {
      v4 a = broadcast(h / 6.0) * load(sum[r] + 4 * v);
      if (v == r / 4) a += unit(r % 4);
      store(step[r] + 4 * v, a);
    }
  }
}

CONI_KERNEL_VARIANTS(rk4Sensitivities,
                     (const StateVector* points, const InputVector& u, double h, const FrameMotion& start,
                      const FrameMotion& middle, const FrameMotion& end, Rows& step),
                     (points, u, h, start, middle, end, step))

// [A B] of several substeps: total = step total + [0 B_step].
CONI_INLINE void chainSensitivitiesBody(const Rows& step, Rows& total) {
  alignas(32) Rows product;
  for (int r = 0; r < kStateSize; ++r) {
    combination<4, kStateSize>(product[r], nullptr, step[r], 1, total[0], kWidth);
    for (int c = kInputColumn; c < kInputColumn + kInputSize; ++c) product[r][c] += step[r][c];
  }
  for (int r = 0; r < kStateSize; ++r) copy<kWidth>(total[r], product[r]);
}

CONI_KERNEL_VARIANTS(chainSensitivities, (const Rows& step, Rows& total), (step, total))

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
  // eq. rotdot: q_dot = 1/2 q (x) (0, w) - 1/2 (0, Omega) (x) q = 1/2 (right(0, w) - left(0, Omega)) q,
  // that matrix written out (it is skew: its diagonal is zero).
  const double a = u(1), b = u(2), c = u(3), ox = omega.x(), oy = omega.y(), oz = omega.z();
  x_dot(6) = 0.5 * ((ox - a) * q(1) + (oy - b) * q(2) + (oz - c) * q(3));
  x_dot(7) = 0.5 * ((a - ox) * q(0) + (c + oz) * q(2) - (b + oy) * q(3));
  x_dot(8) = 0.5 * ((b - oy) * q(0) - (c + oz) * q(1) + (a + ox) * q(3));
  x_dot(9) = 0.5 * ((c - oz) * q(0) + (b + oy) * q(1) - (a + ox) * q(2));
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
  StateVector state = x;
  FrameMotion start = frame;
  if (A == nullptr && B == nullptr) {
    for (int s = 0; s < substeps; ++s) {
      const FrameMotion middle = frameAfter(start, 0.5 * h), end = frameAfter(start, h);
      state = rk4Step(state, u, h, [&](double tau) { return tau == 0.0 ? start : (tau < h ? middle : end); });
      start = end;
    }
    return state;
  }
  // Exact sensitivities through the RK4 stages (plain form: tests/reference/plain_mpc.cpp).
  alignas(32) Rows step, total;
  StateVector points[4];
  for (int s = 0; s < substeps; ++s) {
    const FrameMotion middle = frameAfter(start, 0.5 * h), end = frameAfter(start, h);
    StateVector next;
    rk4Points(state, u, h, start, middle, end, points, next);
    rk4Sensitivities(points, u, h, start, middle, end, s == 0 ? total : step);
    if (s > 0) chainSensitivities(step, total);
    state = next;
    start = end;
  }
  for (int r = 0; r < kStateSize; ++r) {
    if (A)
      for (int c = 0; c < kStateSize; ++c) (*A)(r, c) = total[r][c];
    if (B)
      for (int c = 0; c < kInputSize; ++c) (*B)(r, c) = total[r][kInputColumn + c];
  }
  return state;
}

}  // namespace coni::mpc
