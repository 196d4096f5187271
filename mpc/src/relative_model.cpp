#include "coni/mpc/relative_model.hpp"

#include <cstddef>
#include <cstdint>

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

// The RK4 sensitivities are kept row by row: row r of d x / d (x0, u), 16 wide so that each
// row is four AVX vectors, laid out [p v | 0 0 | q | T w]. Vectors 0 and 1 (the columns of
// p0 and v0) are nonzero only in the p and v rows and depend on the frame motion alone
// (d(v_dot)/d(p, v) is a function of Omega and beta; q and the inputs do not enter them):
// "the frame part", the same at every node of a horizon whose Omega is held, so computed
// once per frame. Vectors 2 and 3 (the columns of q0 and u) depend on the state: "the
// state part", computed at every node.
constexpr int kWidth = 16;
constexpr int kInputColumn = 12;  // column of dT; dw follow (dq0: 8-11)
constexpr int kFrameRows = 6;
using Rows = double[kStateSize][kWidth];
using FrameRows = double[kFrameRows][8];  // vectors 0 and 1 of the p and v rows

// The column of d/dx0_r in a row.
constexpr int stateColumn(int r) { return r < 6 ? r : r + 2; }

// The frame-only blocks of the continuous Jacobian: d(v_dot)/dp = -[beta]x - [Omega]x^2
// - D [Omega]x, d(v_dot)/dv = -2 [Omega]x - D (D the drag held over the frame). Row r is
// [d(v_dot_r)/dp, d(v_dot_r)/dv, 0, 0]: the frame part's first stage row as it stands, and the
// coefficients of the later stages' sums in their order.
struct alignas(32) FrameJacobian {
  double v[3][8];
  double& vp(int r, int c) { return v[r][c]; }
  double& vv(int r, int c) { return v[r][3 + c]; }
};

// The state-dependent blocks of the continuous Jacobian at one RK4 stage.
// The input columns are kept as the 4-wide vectors the sensitivities add (lane 0 the column
// of T, lanes 1-3 those of w).
struct alignas(32) StageJacobian {
  double v_q[3][4];  // T d(R e3)/dq
  double v_T[3][4];  // R(q) e3, in lane 0
  double q_q[4][4];  // 1/2 (right(0, w) - left(0, Omega)); its diagonal is zero
  double q_w[4][4];  // 1/2 left(q), its last three columns, in lanes 1-3
};

// Whether the frame carries a drag model. The later frames of a step carry the first's
// (frameAfter copies it), so discreteStep asks once and tells the kernels.
CONI_INLINE bool carriesDrag(const FrameMotion& frame) {
  // An entry other than +0 or -0 (a NaN too, as != 0.0 says): its bits without the sign bit
  // are nonzero. One OR of the words instead of nine compares.
  const double* D = frame.drag_N_per_s.data();
  std::uint64_t bits = 0;
  for (int i = 0; i < 9; ++i) {
    std::uint64_t word;
    std::memcpy(&word, D + i, sizeof word);
    bits |= word << 1;
  }
  return bits != 0;
}

CONI_INLINE void frameJacobian(const FrameMotion& frame, const double* rate, FrameJacobian& J, bool drag) {
  const double ox = rate[0], oy = rate[1], oz = rate[2];
  const double bx = frame.angular_accel_N_radps2.x(), by = frame.angular_accel_N_radps2.y(), bz = frame.angular_accel_N_radps2.z();
  const double o[3] = {ox, oy, oz}, o2 = ox * ox + oy * oy + oz * oz;
  // [Omega]x^2 = Omega Omega' - |Omega|^2 I.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) J.vp(r, c) = -(o[r] * o[c] - (r == c ? o2 : 0.0));
  J.vp(0, 1) += bz, J.vp(0, 2) -= by, J.vp(1, 0) -= bz, J.vp(1, 2) += bx, J.vp(2, 0) += by, J.vp(2, 1) -= bx;
  J.vv(0, 0) = 0.0, J.vv(0, 1) = 2.0 * oz, J.vv(0, 2) = -2.0 * oy;
  J.vv(1, 0) = -2.0 * oz, J.vv(1, 1) = 0.0, J.vv(1, 2) = 2.0 * ox;
  J.vv(2, 0) = 2.0 * oy, J.vv(2, 1) = -2.0 * ox, J.vv(2, 2) = 0.0;
  for (int r = 0; r < 3; ++r) J.v[r][6] = J.v[r][7] = 0.0;
  if (!drag) return;  // the paper's model: not one rounding changed
  const Eigen::Matrix3d& D = frame.drag_N_per_s;
  const double skew_o[3][3] = {{0.0, -oz, oy}, {oz, 0.0, -ox}, {-oy, ox, 0.0}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      J.vp(r, c) -= D(r, 0) * skew_o[0][c] + D(r, 1) * skew_o[1][c] + D(r, 2) * skew_o[2][c];
      J.vv(r, c) -= D(r, c);
    }
}

// The AVX2 variant takes R(q) e3 as the RK4 points computed it at this point (`direction`:
// the same expression in the same variant, so the same bits) instead of computing it again;
// with kRates false, q_q is not formed (the stage shares another's: the same Omega and u).
template <bool kAvx, bool kRates = true>
CONI_INLINE void stageJacobian(const StateVector& x, const InputVector& u, const double* rate, const double* direction,
                               StageJacobian& J) {
  // Whole rows at a time: each entry is a permuted, sign-flipped product or sum of the same
  // operands as in relativeDynamicsJacobians, so it rounds as that scalar form does.
  const double w = x(6), qx = x(7), qy = x(8), qz = x(9);
  const v4 q = load(x.data() + 6), zero4 = broadcast(0.0);
  // Sign patterns (exact).
  const v4 kSign0 = v4{-1.0, -1.0, 1.0, 1.0};
  const v4 kSign1 = v4{1.0, -1.0, -1.0, 1.0};
  const v4 kSign2 = v4{1.0, 1.0, 1.0, -1.0};
  const v4 kSign3 = v4{1.0, 1.0, -1.0, 1.0};
  const v4 kSign4 = v4{1.0, -1.0, 1.0, 1.0};
  const v4 two_T = broadcast(2.0 * u(0));  // T (2 q_i) = (2 T) q_i exactly
  store(J.v_q[0], CONI_SHUFFLE(q, q, 2, 3, 0, 1) * two_T);
  store(J.v_q[1], CONI_SHUFFLE(q, q, 1, 0, 3, 2) * kSign0 * two_T);
  store(J.v_q[2], q * kSign1 * two_T);
  if constexpr (kAvx) {
    const v4 d = load(direction);
    store(J.v_T[0], CONI_SHUFFLE(d, zero4, 0, 4, 4, 4));
    store(J.v_T[1], CONI_SHUFFLE(d, zero4, 1, 4, 4, 4));
    store(J.v_T[2], CONI_SHUFFLE(d, zero4, 2, 4, 4, 4));
  } else {
    store(J.v_T[0], v4{2.0 * (w * qy + qx * qz), 0.0, 0.0, 0.0});
    store(J.v_T[1], v4{2.0 * (qy * qz - w * qx), 0.0, 0.0, 0.0});
    store(J.v_T[2], v4{w * w - qx * qx - qy * qy + qz * qz, 0.0, 0.0, 0.0});
  }
  const v4 half = broadcast(0.5);
  if constexpr (kRates) {
    // 1/2 (right(0, w) - left(0, Omega)): row r from U = (0, w_B) and O = (0, Omega).
    const v4 U = v4{0.0, u(1), u(2), u(3)};
    const v4 O = v4{0.0, rate[0], rate[1], rate[2]};
    store(J.q_q[0], half * (O - U));
    store(J.q_q[1], half * (CONI_SHUFFLE(U, U, 1, 0, 3, 2) * kSign2 - CONI_SHUFFLE(O, O, 1, 0, 3, 2) * kSign3));
    store(J.q_q[2], half * (CONI_SHUFFLE(U, U, 2, 3, 0, 1) * kSign4 - CONI_SHUFFLE(O, O, 2, 3, 0, 1) * kSign2));
    store(J.q_q[3], half * (CONI_SHUFFLE(U, U, 3, 2, 1, 0) * kSign3 - CONI_SHUFFLE(O, O, 3, 2, 1, 0) * kSign4));
  }
  // 1/2 left(q)'s last three columns, in lanes 1-3 (lane 0 exactly +0: the column of T).
  const v4 hq = half * q;  // 1/2 q_i exactly
  store(J.q_w[0], CONI_SHUFFLE(zero4, -hq, 0, 5, 6, 7));
  store(J.q_w[1], CONI_SHUFFLE(zero4, hq * kSign2, 0, 4, 7, 6));
  store(J.q_w[2], CONI_SHUFFLE(zero4, hq * kSign4, 0, 7, 4, 5));
  store(J.q_w[3], CONI_SHUFFLE(zero4, hq * kSign3, 0, 6, 5, 4));
}

// The frame part of K = df/dx Y, row by row (vectors 0-1 of rows 0-5; the q rows of Y are
// zero there); at the first stage Y = [I 0]. Each row of K goes straight into the weighted
// sum of the stages and into the next stage point Y_next = [I 0] + c K.
template <bool kFirst, bool kNext>
CONI_INLINE void frameStageRows(const FrameJacobian& F, const double (*Y)[8], double weight, double c, double (*sum)[8],
                                double (*Y_next)[8]) {
  auto identity = [](int r, int v) CONI_INLINE_LAMBDA { return stateColumn(r) / 4 == v; };
  // Rows stay in registers until stored: no narrow store is read back wide (a stall).
  auto finish = [&](int r, const v4* row) CONI_INLINE_LAMBDA {
    for (int v = 0; v < 2; ++v) {
      if (kFirst) store(sum[r] + 4 * v, row[v]);
      else store(sum[r] + 4 * v, load(sum[r] + 4 * v) + broadcast(weight) * row[v]);
    }
    if (kNext) {
      for (int v = 0; v < 2; ++v) {
        v4 next = broadcast(c) * row[v];
        if (identity(r, v)) next += unit(stateColumn(r) % 4);
        store(Y_next[r] + 4 * v, next);
      }
    }
  };
#pragma GCC unroll 3
  for (int r = 0; r < 3; ++r) {  // p_dot = v
    v4 row[2];
    for (int v = 0; v < 2; ++v) {
      if (kFirst) row[v] = identity(3 + r, v) ? unit(stateColumn(3 + r) % 4) : broadcast(0.0);
      else row[v] = load(Y[3 + r] + 4 * v);
    }
    finish(r, row);
  }
#pragma GCC unroll 3
  for (int r = 0; r < 3; ++r) {  // v_dot
    v4 row[2] = {};
    if (kFirst) {
      row[0] = load(F.v[r]);
      row[1] = load(F.v[r] + 4);
    } else {
      accumulate<2, 6>(row, F.v[r], 1, Y[0], 8);
    }
    finish(3 + r, row);
  }
}

// One stage of the state part of K = df/dx Y + [0 | df/du] and of the RK4 sums, for one of
// its two vectors (kV 0: the columns of q0, kV 1: those of T and w; each evolves on its
// own): S (+)= weight K, Y = [I 0] + c K. The structure the model gives is skipped, never
// multiplied: at stage 1, Y = [I 0] (K is df/du and the q columns of df/dx); at stage 2,
// Y's p rows are zero (p_dot = v, and Y_1's v rows are zero in these columns); df/dq of
// q_dot has a zero diagonal, and so has d(v_dot)/dv without drag. Each entry's operations
// are those of the plain sums in their order, less the terms that are exactly zero, so the
// results are those of the full products bit for bit. The coefficients are read where they
// are used (opaque: see small_kernels.hpp), each one broadcast from memory.
template <int kStage, bool kDrag, bool kInputs>
CONI_INLINE void stateStage(const FrameJacobian* F, const StageJacobian* J, const double (*q_q)[4], double c, v4 (*Y)[2],
                            v4 (*S)[2]) {
  constexpr int kVectors = kInputs ? 2 : 1;  // without the inputs' columns, vector 0 alone
  v4 K[kStateSize][2];
#pragma GCC unroll 3
  for (int r = 0; r < 3; ++r)  // p_dot = v
    for (int v = 0; v < kVectors; ++v) K[r][v] = kStage == 1 ? broadcast(0.0) : Y[3 + r][v];
#pragma GCC unroll 3
  for (int r = 0; r < 3; ++r) {  // v_dot
    v4* row = K[3 + r];
    if (kStage == 1) {
      row[0] = load(J->v_q[r]);
      if (kInputs) row[1] = load(J->v_T[r]);
      continue;
    }
    row[0] = row[1] = broadcast(0.0);
    auto term = [&](double coefficient, const v4* y) CONI_INLINE_LAMBDA {
      const v4 a = broadcast(coefficient);
      row[0] += a * y[0];
      if (kInputs) row[1] += a * y[1];
    };
    if (kStage > 2)
#pragma GCC unroll 3
      for (int i = 0; i < 3; ++i) term(F->v[r][i], Y[i]);
#pragma GCC unroll 3
    for (int i = 0; i < 3; ++i)
      if (kDrag || i != r) term(F->v[r][3 + i], Y[3 + i]);
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) term(J->v_q[r][i], Y[6 + i]);
    if (kInputs) row[1] += load(J->v_T[r]);  // column 12: dT
  }
#pragma GCC unroll 4
  for (int r = 0; r < 4; ++r) {  // q_dot
    v4* row = K[6 + r];
    if (kStage == 1) {
      row[0] = load(q_q[r]);
      if (kInputs) row[1] = load(J->q_w[r]);
      continue;
    }
    row[0] = row[1] = broadcast(0.0);
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) {
      if (i == r) continue;
      const v4 a = broadcast(q_q[r][i]);
      row[0] += a * Y[6 + i][0];
      if (kInputs) row[1] += a * Y[6 + i][1];
    }
    if (kInputs) row[1] += load(J->q_w[r]);  // columns 13-15: dw
  }
  constexpr double weight = kStage == 2 || kStage == 3 ? 2.0 : 1.0;
#pragma GCC unroll 10
  for (int r = 0; r < kStateSize; ++r)
    for (int v = 0; v < kVectors; ++v) {
      if (kStage == 1) S[r][v] = K[r][v];
      else if (kStage == 2 && r < 3) S[r][v] = broadcast(weight) * K[r][v];  // S_1's p rows are zero
      else S[r][v] = S[r][v] + broadcast(weight) * K[r][v];
    }
  if (kStage == 4) return;
#pragma GCC unroll 10
  for (int r = kStage == 1 ? 3 : 0; r < kStateSize; ++r)  // Y_2's p rows stay zero (unread)
    for (int v = 0; v < kVectors; ++v) {
      v4 next = broadcast(c) * K[r][v];
      if (v == 0 && r >= 6) next += unit(r - 6);
      Y[r][v] = next;
    }
}

// x_dot = f(x, u; frame) on plain arrays, the arithmetic of relativeDynamics (which calls it)
// term for term: no Eigen temporaries, and built into both kernel variants.
CONI_INLINE void dynamicsBody(const double* x, const double* u, const FrameMotion& frame, const double* rate,
                              double* x_dot, bool drag) {
  const double px = x[0], py = x[1], pz = x[2], vx = x[3], vy = x[4], vz = x[5];
  const double w = x[6], qx = x[7], qy = x[8], qz = x[9];
  const double* o = rate;
  const double* b = frame.angular_accel_N_radps2.data();
  const double* f = frame.specific_force_N_mps2.data();
  const double ox = o[0], oy = o[1], oz = o[2];
  x_dot[0] = vx, x_dot[1] = vy, x_dot[2] = vz;
  // eq. v_dot_imu: -beta x p - 2 Omega x v - Omega x (Omega x p) + T R(q) e3 - f, and the
  // drag -D (v + Omega x p) when the frame carries one.
  const double cx = oy * pz - oz * py, cy = oz * px - ox * pz, cz = ox * py - oy * px;  // Omega x p
  const double T = u[0];
  x_dot[3] = -(b[1] * pz - b[2] * py) - 2.0 * (oy * vz - oz * vy) - (oy * cz - oz * cy) + T * (2.0 * (w * qy + qx * qz)) - f[0];
  x_dot[4] = -(b[2] * px - b[0] * pz) - 2.0 * (oz * vx - ox * vz) - (oz * cx - ox * cz) + T * (2.0 * (qy * qz - w * qx)) - f[1];
  x_dot[5] = -(b[0] * py - b[1] * px) - 2.0 * (ox * vy - oy * vx) - (ox * cy - oy * cx) + T * (w * w - qx * qx - qy * qy + qz * qz) - f[2];
  if (drag) {
    const double* D = frame.drag_N_per_s.data();  // column-major
    const double ax = vx + cx, ay = vy + cy, az = vz + cz;  // v + Omega x p: the velocity through air at rest in W
    x_dot[3] -= D[0] * ax + D[3] * ay + D[6] * az;
    x_dot[4] -= D[1] * ax + D[4] * ay + D[7] * az;
    x_dot[5] -= D[2] * ax + D[5] * ay + D[8] * az;
  }
  // eq. rotdot: q_dot = 1/2 (right(0, w) - left(0, Omega)) q, that skew matrix written out.
  const double wa = u[1], wb = u[2], wc = u[3];
  x_dot[6] = 0.5 * ((ox - wa) * qx + (oy - wb) * qy + (oz - wc) * qz);
  x_dot[7] = 0.5 * ((wa - ox) * w + (wc + oz) * qy - (wb + oy) * qz);
  x_dot[8] = 0.5 * ((wb - oy) * w - (wc + oz) * qx + (wa + ox) * qz);
  x_dot[9] = 0.5 * ((wc - oz) * w + (wb + oy) * qx - (wa + ox) * qy);
}

// Lanes (y, z, x) and (z, x, y) of a vector's first three: a x b = yzx(a) zxy(b) - zxy(a) yzx(b).
CONI_INLINE v4 yzx(v4 a) { return CONI_SHUFFLE(a, a, 1, 2, 0, 3); }
CONI_INLINE v4 zxy(v4 a) { return CONI_SHUFFLE(a, a, 2, 0, 1, 3); }

// Omega at an RK4 step's start, middle and end (frameAfter's sums); f, beta and the drag are
// the step's first frame's throughout (frameAfter copies them). The kernels take the frame
// and these rather than three whole frames: two copies of a frame fewer a step.
// Each is four wide, lane 3 zero: one load makes the vector (and no lane-zeroing move, which
// valgrind 3.19 cannot decode).
struct alignas(32) StepRates {
  double start[4], middle[4], end[4];
};

CONI_INLINE StepRates stepRates(const FrameMotion& frame, double h) {
  StepRates rates;
  const double* o = frame.rate_N_radps.data();
  const double* b = frame.angular_accel_N_radps2.data();
  const double half = 0.5 * h;
  for (int i = 0; i < 3; ++i) {  // frameAfter(frame, h / 2) and frameAfter(frame, h) term for term
    rates.start[i] = o[i];
    rates.middle[i] = o[i] + half * b[i];
    rates.end[i] = o[i] + h * b[i];
  }
  rates.start[3] = rates.middle[3] = rates.end[3] = 0.0;
  return rates;
}

// What dynamicsVector takes from one frame and the inputs: Omega and its permutations, beta,
// f, and the coefficients of q_dot's three terms (they depend on w and Omega alone).
struct FrameVectors {
  v4 o_yzx, o_zxy, b, f, a1, a2, a3;
};

CONI_INLINE v4 load3(const double* p) { return v4{p[0], p[1], p[2], 0.0}; }

CONI_INLINE FrameVectors frameVectors(const FrameMotion& frame, const double* rate, const double* u) {
  FrameVectors V;
  const v4 o = load(rate);  // lane 3 zero
  V.o_yzx = yzx(o), V.o_zxy = zxy(o);
  V.b = load3(frame.angular_accel_N_radps2.data());
  V.f = load3(frame.specific_force_N_mps2.data());
  // dynamicsBody's q_dot, lane r the row 6 + r: 1/2 (a1 b1 + a2 b2 + a3 b3), b_i lanes of q,
  // a_i from (w - Omega) or (w + Omega) with the row's signs (negations are exact, and t - x y
  // is t + (-x) y exactly, fused or not).
  const v4 w = load(u);  // (T, wa, wb, wc)
  const v4 minus_first = v4{-1.0, 1.0, 1.0, 1.0};
  V.a1 = (CONI_SHUFFLE(w, w, 1, 1, 2, 3) - CONI_SHUFFLE(o, o, 0, 0, 1, 2)) * minus_first;
  V.a2 = (CONI_SHUFFLE(w, w, 2, 3, 3, 2) + CONI_SHUFFLE(o, o, 1, 2, 2, 1) * minus_first) * v4{-1.0, 1.0, -1.0, 1.0};
  V.a3 = (CONI_SHUFFLE(w, w, 3, 2, 1, 1) + CONI_SHUFFLE(o, o, 2, 1, 0, 0) * minus_first) * v4{-1.0, -1.0, 1.0, -1.0};
  return V;
}

// dynamicsBody four-wide, for the AVX2 variant: p, v and q as vectors (x_dot's p part is v),
// each lane's operations those of the scalar form in its order. Lane 3 of p, v and of the
// returned v_dot is not used.
CONI_INLINE void dynamicsVector(v4 P, v4 V, v4 Q, const FrameVectors& F, double T, const FrameMotion& frame, bool drag,
                                v4& v_dot, v4& q_dot, double* direction_out) {
  const v4 C = F.o_yzx * zxy(P) - F.o_zxy * yzx(P);  // Omega x p
  const double w = Q[0], qx = Q[1], qy = Q[2], qz = Q[3];
  const v4 direction = v4{2.0 * (w * qy + qx * qz), 2.0 * (qy * qz - w * qx), w * w - qx * qx - qy * qy + qz * qz, 0.0};
  store(direction_out, direction);  // R(q) e3, for the state part's stage Jacobian
  v_dot = -(yzx(F.b) * zxy(P) - zxy(F.b) * yzx(P)) - 2.0 * (F.o_yzx * zxy(V) - F.o_zxy * yzx(V)) -
          (F.o_yzx * zxy(C) - F.o_zxy * yzx(C)) + broadcast(T) * direction - F.f;
  if (drag) {
    const double* D = frame.drag_N_per_s.data();  // column-major
    const v4 A = V + C;
    v_dot = v_dot - (load3(D) * broadcast(A[0]) + load3(D + 3) * broadcast(A[1]) + load3(D + 6) * broadcast(A[2]));
  }
  q_dot = 0.5 * (F.a1 * CONI_SHUFFLE(Q, Q, 1, 0, 0, 0) + F.a2 * CONI_SHUFFLE(Q, Q, 2, 2, 1, 1) +
                 F.a3 * CONI_SHUFFLE(Q, Q, 3, 3, 3, 2));
}

// A state's three vectors stored: p, then v over p's unused lane, then q over v's.
CONI_INLINE void storeState(double* x, v4 P, v4 V, v4 Q) {
  store(x, P);
  store(x + 3, V);
  store(x + 6, Q);
}

// The four RK4 stage points and the next state of one RK4 step (rk4Step's arithmetic). Both
// paths of discreteStep (with and without Jacobians) take it, so their states agree bit for
// bit in either variant. The AVX2 variant forms them four-wide, each lane as the scalar form.
template <bool kAvx>
CONI_INLINE void rk4PointsBody(const StateVector& x, const InputVector& u, double h, const FrameMotion& frame,
                               const StepRates& rates, bool drag, StateVector* points, double (*directions)[4],
                               StateVector& next) {
  if constexpr (kAvx) {
    const double* x0 = x.data();
    const v4 P0 = load(x0), V0 = load(x0 + 3), Q0 = load(x0 + 6);
    const v4 half = broadcast(0.5 * h), sixth = broadcast(h / 6.0), two = broadcast(2.0);
    const double T = u(0);
    const FrameVectors Fs = frameVectors(frame, rates.start, u.data()), Fm = frameVectors(frame, rates.middle, u.data()),
                       Fe = frameVectors(frame, rates.end, u.data());
    points[0] = x;
    v4 Pk[4], Vk[4], Qk[4];  // the stages' slopes: p_dot = v, v_dot, q_dot
    Pk[0] = V0;
    dynamicsVector(P0, V0, Q0, Fs, T, frame, drag, Vk[0], Qk[0], directions[0]);
    v4 P = P0 + half * Pk[0], V = V0 + half * Vk[0], Q = Q0 + half * Qk[0];
    storeState(points[1].data(), P, V, Q);
    Pk[1] = V;
    dynamicsVector(P, V, Q, Fm, T, frame, drag, Vk[1], Qk[1], directions[1]);
    P = P0 + half * Pk[1], V = V0 + half * Vk[1], Q = Q0 + half * Qk[1];
    storeState(points[2].data(), P, V, Q);
    Pk[2] = V;
    dynamicsVector(P, V, Q, Fm, T, frame, drag, Vk[2], Qk[2], directions[2]);
    const v4 full = broadcast(h);
    P = P0 + full * Pk[2], V = V0 + full * Vk[2], Q = Q0 + full * Qk[2];
    storeState(points[3].data(), P, V, Q);
    Pk[3] = V;
    dynamicsVector(P, V, Q, Fe, T, frame, drag, Vk[3], Qk[3], directions[3]);
    P = P0 + sixth * (Pk[0] + two * Pk[1] + two * Pk[2] + Pk[3]);
    V = V0 + sixth * (Vk[0] + two * Vk[1] + two * Vk[2] + Vk[3]);
    Q = Q0 + sixth * (Qk[0] + two * Qk[1] + two * Qk[2] + Qk[3]);
    storeState(next.data(), P, V, Q);  // x0 is read only above: next may be x
    return;
  }
  double k[4][kStateSize];
  const double* x0 = x.data();
  const double half = 0.5 * h, sixth = h / 6.0;
  points[0] = x;
  dynamicsBody(x0, u.data(), frame, rates.start, k[0], drag);
  for (int i = 0; i < kStateSize; ++i) points[1](i) = x0[i] + half * k[0][i];
  dynamicsBody(points[1].data(), u.data(), frame, rates.middle, k[1], drag);
  for (int i = 0; i < kStateSize; ++i) points[2](i) = x0[i] + half * k[1][i];
  dynamicsBody(points[2].data(), u.data(), frame, rates.middle, k[2], drag);
  for (int i = 0; i < kStateSize; ++i) points[3](i) = x0[i] + h * k[2][i];
  dynamicsBody(points[3].data(), u.data(), frame, rates.end, k[3], drag);
  for (int i = 0; i < kStateSize; ++i) next(i) = x0[i] + sixth * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
}

CONI_KERNEL_VARIANTS_ISA(rk4Points,
                         (const StateVector& x, const InputVector& u, double h, const FrameMotion& frame,
                          const StepRates& rates, bool drag, StateVector* points, double (*directions)[4],
                          StateVector& next),
                         (x, u, h, frame, rates, drag, points, directions, next))

// The frame part of one RK4 step's sensitivities, with what the state part takes from it.
struct FramePart {
  FrameJacobian F[3];          // at the step's start, middle and end
  alignas(32) FrameRows rows;  // vectors 0-1 of the p and v rows of [A B]
  double columns[kFrameRows * kStateSize];  // A's first six columns as Eigen stores them (q rows zero)
};

// One RK4 step's sensitivities: K_i = F_i ([I 0] + c_i h K_{i-1}) + [0 G_i], and
// [A B] = [I 0] + h/6 (K_1 + 2 K_2 + 2 K_3 + K_4). The frame part (frameSensitivities) and
// the state part (stateSensitivities) separately. The frame part fills the whole FramePart:
// the frame Jacobians it is computed from (the state part's too), its rows, and A's first
// six columns.
template <bool kAvx>
CONI_INLINE void frameSensitivitiesBody(double h, const FrameMotion& frame, const StepRates& rates, bool drag,
                                        FramePart& part) {
  alignas(32) FrameRows Y[2], sum;
  FrameJacobian* F = part.F;
  frameJacobian(frame, rates.start, F[0], drag);
  frameJacobian(frame, rates.middle, F[1], drag);
  frameJacobian(frame, rates.end, F[2], drag);
  // The stages read F from memory (opaque: see small_kernels.hpp), each coefficient one
  // broadcast: GCC otherwise forwards the stored entries and broadcasts them in registers
  // (two instructions each).
  const FrameJacobian* G = opaque(F);
  frameStageRows<true, true>(G[0], nullptr, 1.0, 0.5 * h, sum, Y[0]);
  frameStageRows<false, true>(G[1], Y[0], 2.0, 0.5 * h, sum, Y[1]);
  frameStageRows<false, true>(G[1], Y[1], 2.0, h, sum, Y[0]);
  frameStageRows<false, false>(G[2], Y[0], 1.0, 0.0, sum, Y[1]);
  v4 step[kFrameRows][2];
  for (int r = 0; r < kFrameRows; ++r) {
    for (int v = 0; v < 2; ++v) {
      v4 a = broadcast(h / 6.0) * load(sum[r] + 4 * v);
      if (stateColumn(r) / 4 == v) a += unit(stateColumn(r) % 4);
      step[r][v] = a;
      store(part.rows[r] + 4 * v, a);
    }
  }
  // A's columns 0-5: rows 0-5 of each from the rows above, rows 6-9 zero.
  double* const columns = part.columns;
  if constexpr (kAvx) {
    const v4 zero4 = broadcast(0.0);
    for (int v = 0; v < 2; ++v) {
      v4 top[4] = {step[0][v], step[1][v], step[2][v], step[3][v]};
      v4 bottom[4] = {step[4][v], step[5][v], zero4, zero4};
      transpose4<kAvx>(top[0], top[1], top[2], top[3]);
      transpose4<kAvx>(bottom[0], bottom[1], bottom[2], bottom[3]);
      for (int j = 0; j < (v == 0 ? 4 : 2); ++j) {
        double* column = columns + (4 * v + j) * kStateSize;
        store(column, top[j]);
        store(column + 4, bottom[j]);
        std::memset(column + 8, 0, 2 * sizeof(double));
      }
    }
  } else {
    zero<kFrameRows * kStateSize>(columns);
    for (int c = 0; c < kFrameRows; ++c)
      for (int r = 0; r < kFrameRows; ++r) columns[c * kStateSize + r] = part.rows[r][c];
  }
}

CONI_KERNEL_VARIANTS_ISA(frameSensitivities,
                         (double h, const FrameMotion& frame, const StepRates& rates, bool drag, FramePart& part),
                         (h, frame, rates, drag, part))

// The state part's four stages from the stage Jacobians J, for vector 0 (the columns of q0)
// and, with kInputs, vector 1 (those of T and w): each evolves on its own, so dropping vector
// 1 leaves vector 0's arithmetic as it was.
template <bool kDrag, bool kInputs>
CONI_INLINE void stateStages(const StageJacobian* J, const FrameJacobian* F, double h, v4 (*S)[2]) {
  v4 Y[kStateSize][2];
  stateStage<1, kDrag, kInputs>(F, J, J[0].q_q, 0.5 * h, Y, S);
  stateStage<2, kDrag, kInputs>(F + 1, J + 1, J[1].q_q, 0.5 * h, Y, S);
  stateStage<3, kDrag, kInputs>(F + 1, J + 2, J[1].q_q, h, Y, S);  // stage 2's: the same Omega (middle) and u
  stateStage<4, kDrag, kInputs>(F + 2, J + 3, J[3].q_q, 0.0, Y, S);
#pragma GCC unroll 10
  for (int r = 0; r < kStateSize; ++r)
    for (int v = 0; v < (kInputs ? 2 : 1); ++v) {
      v4 a = broadcast(h / 6.0) * S[r][v];
      if (v == 0 && r >= 6) a += unit(r - 6);
      S[r][v] = a;
    }
}

// The state part of [A B]: into vectors 2-3 of `rows` when given, else straight into Eigen's
// column-major A and, with kInputs, B (in AVX2 by 4 x 4 transposes in registers), A's first
// six columns copied from the frame part (four-wide: a memcpy of this size is a `rep movs`).
// Without kInputs, B's columns are not computed at all. Drag and kInputs are fixed per
// kernel, not branched on inside one: there GCC built the stage Jacobians once, before the
// branch, and copied them into each branch's array (about 110 instructions a node), or
// hoisted the stages' loads out of the branches and spilled them.
template <bool kAvx, bool kDrag, bool kInputs>
CONI_INLINE void stateSensitivitiesOf(const StateVector* points, const double (*directions)[4], const InputVector& u,
                                      double h, const StepRates& rates, const FramePart& part, double (*rows)[kWidth],
                                      double* a, double* b) {
  StageJacobian stage[4];
  stageJacobian<kAvx>(points[0], u, rates.start, directions[0], stage[0]);
  stageJacobian<kAvx>(points[1], u, rates.middle, directions[1], stage[1]);
  stageJacobian<kAvx, false>(points[2], u, rates.middle, directions[2], stage[2]);
  stageJacobian<kAvx>(points[3], u, rates.end, directions[3], stage[3]);
  v4 S[kStateSize][2];
  stateStages<kDrag, kInputs>(opaque(&stage[0]), opaque(&part.F[0]), h, S);
  if (kInputs && rows) {
    for (int r = 0; r < kStateSize; ++r)
      for (int v = 0; v < 2; ++v) store(rows[r] + 8 + 4 * v, S[r][v]);
    return;
  }
#pragma GCC unroll 15
  for (int i = 0; i < kFrameRows * kStateSize; i += 4) store(a + i, load(part.columns + i));
  double* const a_q = a + kFrameRows * kStateSize;
  for (int v = 0; v < (kInputs ? 2 : 1); ++v) {
    double* column = v == 0 ? a_q : b;  // vector 2: the columns of q0; vector 3: those of u
    if constexpr (kAvx) {
      for (int r0 = 0; r0 < 8; r0 += 4) {
        v4 t[4] = {S[r0][v], S[r0 + 1][v], S[r0 + 2][v], S[r0 + 3][v]};
        transpose4<kAvx>(t[0], t[1], t[2], t[3]);
        for (int j = 0; j < 4; ++j) store(column + j * kStateSize + r0, t[j]);
      }
      const v4 even = CONI_SHUFFLE(S[8][v], S[9][v], 0, 4, 2, 6), odd = CONI_SHUFFLE(S[8][v], S[9][v], 1, 5, 3, 7);
      const double* e = reinterpret_cast<const double*>(&even);
      const double* o = reinterpret_cast<const double*>(&odd);
      std::memcpy(column + 8, e, 2 * sizeof(double));
      std::memcpy(column + kStateSize + 8, o, 2 * sizeof(double));
      std::memcpy(column + 2 * kStateSize + 8, e + 2, 2 * sizeof(double));
      std::memcpy(column + 3 * kStateSize + 8, o + 2, 2 * sizeof(double));
    } else {
      for (int r = 0; r < kStateSize; ++r)
        for (int j = 0; j < 4; ++j) column[j * kStateSize + r] = S[r][v][j];
    }
  }
}

// The four kernels: with and without drag, with B (and for the rows of several substeps)
// and with A alone.
#define CONI_STATE_SENSITIVITIES(name, drag, inputs)                                                                   \
  template <bool kAvx>                                                                                                 \
  CONI_INLINE void name##Body(const StateVector* points, const double (*directions)[4], const InputVector& u,         \
                              double h, const StepRates& rates, const FramePart& part, double (*rows)[kWidth],         \
                              double* a, double* b) {                                                                  \
    stateSensitivitiesOf<kAvx, drag, inputs>(points, directions, u, h, rates, part, rows, a, b);                       \
  }                                                                                                                    \
  CONI_KERNEL_VARIANTS_ISA(name,                                                                                       \
                           (const StateVector* points, const double (*directions)[4], const InputVector& u, double h, \
                            const StepRates& rates, const FramePart& part, double (*rows)[kWidth], double* a,          \
                            double* b),                                                                                \
                           (points, directions, u, h, rates, part, rows, a, b))
CONI_STATE_SENSITIVITIES(stateSensitivities, false, true)
CONI_STATE_SENSITIVITIES(stateSensitivitiesDrag, true, true)
CONI_STATE_SENSITIVITIES(stateSensitivitiesA, false, false)
CONI_STATE_SENSITIVITIES(stateSensitivitiesADrag, true, false)
#undef CONI_STATE_SENSITIVITIES

// The state part through the kernel for drag and for B wanted or not (rows: B wanted).
CONI_INLINE void stateSensitivitiesFor(bool drag, const StateVector* points, const double (*directions)[4],
                                       const InputVector& u, double h,
                                       const StepRates& rates, const FramePart& part, double (*rows)[kWidth], double* a,
                                       double* b) {
  const bool inputs = rows != nullptr || b != nullptr;
  if (drag) {
    if (inputs) stateSensitivitiesDrag(points, directions, u, h, rates, part, rows, a, b);
    else stateSensitivitiesADrag(points, directions, u, h, rates, part, rows, a, b);
  } else {
    if (inputs) stateSensitivities(points, directions, u, h, rates, part, rows, a, b);
    else stateSensitivitiesA(points, directions, u, h, rates, part, rows, a, b);
  }
}

// [A B] of several substeps: total = step total + [0 B_step] (the zero columns 6-7 stay zero).
CONI_INLINE void chainSensitivitiesBody(const Rows& step, Rows& total) {
  alignas(32) Rows product;
  for (int r = 0; r < kStateSize; ++r) {
    double c[kStateSize];
    for (int i = 0; i < kStateSize; ++i) c[i] = step[r][stateColumn(i)];
    combination<4, kStateSize>(product[r], nullptr, c, 1, total[0], kWidth);
    for (int c = kInputColumn; c < kInputColumn + kInputSize; ++c) product[r][c] += step[r][c];
  }
  for (int r = 0; r < kStateSize; ++r) copy<kWidth>(total[r], product[r]);
}

CONI_KERNEL_VARIANTS(chainSensitivities, (const Rows& step, Rows& total), (step, total))

// The frame part of the last RK4 step asked for, with what it was computed from: a horizon
// whose Omega is held (beta = 0) asks for the same one at every node. The key is the exact
// input (h, and the start's Omega, beta and drag: middle and end follow from them), so a
// hit returns bit for bit what a computation would.
struct FramePartCache {
  bool valid = false;
  bool avx2_fma = false;
  double h = 0.0;
  double key[15] = {};  // Omega, beta, the drag (column-major), as FrameMotion holds them
  FramePart part;
};

thread_local FramePartCache frame_part_cache;

// FrameMotion holds Omega, beta and the drag one after the other: the key is read in place.
static_assert(offsetof(FrameMotion, angular_accel_N_radps2) == offsetof(FrameMotion, rate_N_radps) + 3 * sizeof(double));
static_assert(offsetof(FrameMotion, drag_N_per_s) == offsetof(FrameMotion, rate_N_radps) + 6 * sizeof(double));

// Whether n doubles have the same bits (memcmp's ==, without its call: one OR of the XORs).
template <int n>
CONI_INLINE bool sameBits(const double* a, const double* b) {
  std::uint64_t diff = 0;
  for (int i = 0; i < n; ++i) {
    std::uint64_t x, y;
    std::memcpy(&x, a + i, sizeof x);
    std::memcpy(&y, b + i, sizeof y);
    diff |= x ^ y;
  }
  return diff == 0;
}

__attribute__((noinline)) const FramePart& computeFramePart(double h, const FrameMotion& start, const StepRates& rates,
                                                            bool drag) {
  FramePartCache& cache = frame_part_cache;
  frameSensitivities(h, start, rates, drag, cache.part);
  cache.h = h;
  std::memcpy(cache.key, start.rate_N_radps.data(), sizeof cache.key);
  cache.avx2_fma = avx2Fma();
  cache.valid = true;
  return cache.part;
}

CONI_INLINE const FramePart& framePart(double h, const FrameMotion& start, const StepRates& rates, bool drag) {
  const FramePartCache& cache = frame_part_cache;
  if (cache.valid && cache.avx2_fma == avx2Fma() && sameBits<1>(&h, &cache.h) &&
      sameBits<15>(start.rate_N_radps.data(), cache.key))
    return cache.part;
  return computeFramePart(h, start, rates, drag);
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

Eigen::Matrix3d rotorDragInN(const Eigen::Quaterniond& q_NB, const Eigen::Vector3d& k_B_per_s) {
  const Eigen::Matrix3d R = q_NB.normalized().toRotationMatrix();
  return R * k_B_per_s.asDiagonal() * R.transpose();
}

FrameMotion frameAfter(const FrameMotion& frame, double dt_s) {
  FrameMotion later = frame;
  later.rate_N_radps += dt_s * frame.angular_accel_N_radps2;
  return later;
}

StateVector relativeDynamics(const StateVector& x, const InputVector& u, const FrameMotion& frame) {
  StateVector x_dot;
  dynamicsBody(x.data(), u.data(), frame, frame.rate_N_radps.data(), x_dot.data(), carriesDrag(frame));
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
  if (carriesDrag(frame)) {
    df_dx.block<3, 3>(3, 0) -= frame.drag_N_per_s * omega_skew;
    df_dx.block<3, 3>(3, 3) -= frame.drag_N_per_s;
  }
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
  StateVector state;  // the one result object of every path (returned in place)
  StateVector points[4];
  alignas(32) double directions[4][4];  // R(q) e3 at the points (AVX2 variant)
  const bool drag = carriesDrag(frame);  // frameAfter carries it to every later frame
  if (substeps == 1) {
    // One step (the default), from x and the frame as given: no copies of them.
    const StepRates rates = stepRates(frame, h);
    rk4Points(x, u, h, frame, rates, drag, points, directions, state);  // the points keep what the part below needs
    if (A == nullptr && B == nullptr) return state;
    // Exact sensitivities through the RK4 stages (plain form: tests/reference/plain_mpc.cpp):
    // the frame part's columns as cached, the state part's straight into A and B, with no
    // rows in between.
    const FramePart& part = framePart(h, frame, rates, drag);
    StateJacobian A_unused;
    StateJacobian& a = A ? *A : A_unused;
    stateSensitivitiesFor(drag, points, directions, u, h, rates, part, nullptr, a.data(), B ? B->data() : nullptr);
    return state;
  }
  state = x;
  // The frame at each substep's start: frameAfter's Omega, the rest the first frame's.
  FrameMotion start = frame;
  if (A == nullptr && B == nullptr) {
    for (int s = 0; s < substeps; ++s) {
      const StepRates rates = stepRates(start, h);
      rk4Points(state, u, h, start, rates, drag, points, directions, state);  // reads state only before writing it
      start.rate_N_radps = Eigen::Vector3d(rates.end[0], rates.end[1], rates.end[2]);
    }
    return state;
  }
  // Chaining substeps needs full rows: their d/d(p0, v0) columns are the frame part, zero in
  // the q rows.
  alignas(32) Rows step, total;
  for (int s = 0; s < substeps; ++s) {
    const StepRates rates = stepRates(start, h);
    rk4Points(state, u, h, start, rates, drag, points, directions, state);
    Rows& out = s == 0 ? total : step;
    const FramePart& part = framePart(h, start, rates, drag);
    for (int r = 0; r < kFrameRows; ++r) copy<8>(out[r], part.rows[r]);
    for (int r = kFrameRows; r < kStateSize; ++r) zero<8>(out[r]);
    stateSensitivitiesFor(drag, points, directions, u, h, rates, part, out, nullptr, nullptr);
    if (s > 0) chainSensitivities(step, total);
    start.rate_N_radps = Eigen::Vector3d(rates.end[0], rates.end[1], rates.end[2]);
  }
  for (int r = 0; r < kStateSize; ++r) {
    if (A)
      for (int c = 0; c < kStateSize; ++c) (*A)(r, c) = total[r][stateColumn(c)];
    if (B)
      for (int c = 0; c < kInputSize; ++c) (*B)(r, c) = total[r][kInputColumn + c];
  }
  return state;
}

}  // namespace coni::mpc
