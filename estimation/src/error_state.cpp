#include "coni/estimation/error_state.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "coni/common/rotation.hpp"
#include "kernels.hpp"

namespace coni::estimation {

FilterState predictStep(const FilterState& state, const mpc::InputVector& u, const mpc::FrameMotion& frame, double h_s,
                        ErrorMatrix* Phi) {
  // b_W turns with W as seen from N: over the step, the rotation by -Omega h (Omega at mid-step).
  const Eigen::Vector3d omega_mid = frame.rate_N_radps + 0.5 * h_s * frame.angular_accel_N_radps2;
  const Eigen::Matrix3d half_turn = quaternionFromRotationVector(-0.5 * h_s * omega_mid).toRotationMatrix();
  const Eigen::Matrix3d turn = half_turn * half_turn;  // the same rotation's square: one sine and cosine fewer
  mpc::FrameMotion biased = frame;
  biased.specific_force_N_mps2 -= state.bias_N_mps2 + half_turn * state.world_bias_N_mps2;  // v_dot = ... - (f_measured - b)
  mpc::StateJacobian A;
  FilterState next = state;
  next.x = mpc::discreteStep(state.x, u, biased, h_s, 1, Phi ? &A : nullptr, nullptr);
  const double q_norm = next.x.segment<4>(6).norm();
  next.x.segment<4>(6) /= q_norm;
  next.world_bias_N_mps2 = turn * state.world_bias_N_mps2;
  if (Phi) {
    // e -> x: q = q_hat (x) (1, dtheta / 2); x' -> e': dtheta' = 2 vec(q_hat'^* (x) q' / |q'|).
    // Both maps are the identity on p and v, so M = out A in is formed from A's blocks: the
    // q rows through out's 3 x 4 block, the q columns through in's 4 x 3 block
    // (tests/reference/plain_estimator.cpp has the dense product it replaces).
    const Eigen::Matrix<double, 4, 3> in_q = 0.5 * quaternionLeftMatrix(state.x.segment<4>(6)).rightCols<3>();
    const Eigen::Vector4d q = next.x.segment<4>(6);
    const Eigen::Matrix<double, 3, 4> out_q =
        (2.0 / q_norm) * quaternionLeftMatrix(Eigen::Vector4d(q(0), -q(1), -q(2), -q(3))).bottomRows<3>();
    // A's q rows are zero in the p and v columns (q's motion does not depend on them): so
    // are outA's.
    Eigen::Matrix<double, 9, mpc::kStateSize> outA;
    outA.topRows<6>() = A.topRows<6>();
    outA.bottomLeftCorner<3, 6>().setZero();
    outA.bottomRightCorner<3, 4>().noalias() = out_q.lazyProduct(A.bottomRightCorner<4, 4>());
    Eigen::Matrix<double, 9, 9> M;
    M.leftCols<6>() = outA.leftCols<6>();
    M.rightCols<3>().noalias() = outA.rightCols<4>().lazyProduct(in_q);
    Phi->bottomLeftCorner<6, 9>().setZero();  // the rest is written below
    Phi->block<3, 3>(9, 12).setZero();
    Phi->block<3, 3>(12, 9).setZero();
    Phi->topLeftCorner<9, 9>() = M;
    // The bias acts as a constant acceleration: int_0^h Phi(h, s) E_v ds by the trapezoid rule.
    Phi->block<9, 3>(0, 9) = 0.5 * h_s * M.middleCols<3>(3);
    Phi->block<3, 3>(3, 9) += 0.5 * h_s * Eigen::Matrix3d::Identity();
    Phi->block<3, 3>(9, 9).setIdentity();
    // b_W the same, by the trapezoid rule on its turned value: at the start and the end.
    Phi->block<9, 3>(0, 12) = 0.5 * h_s * M.middleCols<3>(3);
    Phi->block<3, 3>(3, 12) += 0.5 * h_s * turn;
    Phi->block<3, 3>(12, 12) = turn;
  }
  return next;
}

namespace {

using kernels::broadcast;
using kernels::load;
using kernels::loadColumn;
using kernels::v4;

// P from the lower triangles of Q's columns (Q[j][i], i >= j), mirrored.
CONI_EST_INLINE void mirrorLower(const double (*Q)[16], double* p) {
#pragma GCC unroll 15
  for (int j = 0; j < kErrorSize; ++j)
#pragma GCC unroll 15
    for (int i = j; i < kErrorSize; ++i) p[i + kErrorSize * j] = p[j + kErrorSize * i] = Q[j][i];
}

// Z's column i: sum over k in [K0, K1) of Phi(i, k) P(:, k), P's columns padded to 16 rows.
template <int K0, int K1>
CONI_EST_INLINE void propagationColumn(const double* phi, const double (*padded)[16], int i, double* z) {
  v4 acc[4] = {broadcast(0.0), broadcast(0.0), broadcast(0.0), broadcast(0.0)};
#pragma GCC unroll 15
  for (int k = K0; k < K1; ++k) {
    const v4 a = broadcast(phi[i + kErrorSize * k]);
    for (int v = 0; v < 4; ++v) acc[v] += a * load(padded[k] + 4 * v);
  }
  for (int v = 0; v < 4; ++v) kernels::store(z + 4 * v, acc[v]);
}

// (Phi Z)'s column j from vector V0 (rows 4 V0 on) down: the vectors of Phi's columns that
// are not zero, a's rows 0-7 (rows 6, 7 zero), t's and b's rows 0-11, w's rows 0-7 and its
// turn in rows 12-14.
template <int V0>
CONI_EST_INLINE void productColumn(const double* phi, const double (*turn)[4], const double* z, double* q) {
  constexpr int n = kErrorSize;
  v4 acc[4] = {broadcast(0.0), broadcast(0.0), broadcast(0.0), broadcast(0.0)};
  if constexpr (V0 < 2) {
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      const v4 a = broadcast(z[k]);
      for (int v = V0; v < 2; ++v) acc[v] += a * load(phi + n * k + 4 * v);
    }
  }
  if constexpr (V0 < 3) {
#pragma GCC unroll 6
    for (int k = 6; k < 12; ++k) {
      const v4 a = broadcast(z[k]);
      for (int v = V0; v < 3; ++v) acc[v] += a * load(phi + n * k + 4 * v);
    }
  }
#pragma GCC unroll 3
  for (int k = 12; k < n; ++k) {
    const v4 a = broadcast(z[k]);
    for (int v = V0; v < 2; ++v) acc[v] += a * load(phi + n * k + 4 * v);
    acc[3] += a * load(turn[k - 12]);
  }
  for (int v = V0; v < 4; ++v) kernels::store(q + 4 * v, acc[v]);
}

// P = Phi P Phi' on the column-major arrays, for Phi with predictStep's structure (its
// groups a = [p, v], t = dtheta, b, w = b_W):
//   Phi = [Maa Mat Ca Wa; 0 Mtt 0 0; 0 0 I 0; 0 0 0 T]
// (dtheta does not depend on p, v or the biases: those entries are exact zeros, and the
// products skip them). Z = P Phi' first, column i = sum_k Phi(i, k) P(:, k) over the
// nonzeros of Phi's row i; then P = Phi Z, of which the lower triangle is formed and
// mirrored, so that P leaves exactly symmetric. At 15 x 15 Eigen's general product spends
// more on packing than on the arithmetic. P is read from `from` and written to `p` (the same
// array or another: every read comes before the first write), which spares a caller that
// keeps the covariance before the step a copy of it.
CONI_EST_INLINE void propagateCovarianceArraysBody(const double* phi, const double* from, double* p) {
  constexpr int n = kErrorSize, ld = 16;
  // P's columns padded to whole vectors once, for the twelve reads of each below.
  alignas(32) double padded[n][ld];
#pragma GCC unroll 15
  for (int k = 0; k < n; ++k) {
    v4 column[4];
    loadColumn(from + n * k, column);
    for (int v = 0; v < 4; ++v) kernels::store(padded[k] + 4 * v, column[v]);
  }
  alignas(32) double Z[n][ld];
  for (int i = 0; i < 6; ++i) propagationColumn<0, n>(phi, padded, i, Z[i]);
  for (int i = 6; i < 9; ++i) propagationColumn<6, 9>(phi, padded, i, Z[i]);
  for (int i = 9; i < 12; ++i)  // the identity rows: Z's column is P's
    for (int v = 0; v < 4; ++v) kernels::store(Z[i] + 4 * v, load(padded[i] + 4 * v));
  for (int i = 12; i < n; ++i) propagationColumn<12, n>(phi, padded, i, Z[i]);
  // Z(k, j) = Z[j][k]; the lower triangle of Phi Z, mirrored into P. The turn's columns
  // (rows 12-14 of Phi's last three) padded once for their fifteen reads.
  alignas(32) double turn[3][4];
  for (int c = 0; c < 3; ++c) kernels::store(turn[c], kernels::loadTail(phi + n * (12 + c) + 12));
  alignas(32) double Q[n][ld];
#pragma GCC unroll 4
  for (int j = 0; j < 4; ++j) productColumn<0>(phi, turn, Z[j], Q[j]);
#pragma GCC unroll 4
  for (int j = 4; j < 8; ++j) productColumn<1>(phi, turn, Z[j], Q[j]);
#pragma GCC unroll 4
  for (int j = 8; j < 12; ++j) productColumn<2>(phi, turn, Z[j], Q[j]);
#pragma GCC unroll 3
  for (int j = 12; j < n; ++j) productColumn<3>(phi, turn, Z[j], Q[j]);
  mirrorLower(Q, p);
}

CONI_EST_VARIANTS(void, propagateCovarianceArrays, (const double* phi, const double* from, double* p), (phi, from, p))

// Columns [J0, J1) of X - Y K' from vector J0 / 4 (row 4 (J0 / 4)) down, into Q's columns.
template <int M, int J0, int J1>
CONI_EST_INLINE void lowerColumns(const double (*X)[16], const double (*Y)[16], const double (*Kt)[16], double (*Q)[16]) {
  constexpr int v0 = J0 / 4;
#pragma GCC unroll 4
  for (int j = J0; j < J1; ++j) {
    v4 acc[4];
    for (int v = v0; v < 4; ++v) acc[v] = load(X[j] + 4 * v);
#pragma GCC unroll 9
    for (int m = 0; m < M; ++m) {
      const v4 a = broadcast(Kt[m][j]);
      for (int v = v0; v < 4; ++v) acc[v] -= a * load(Y[m] + 4 * v);
    }
    for (int v = v0; v < 4; ++v) kernels::store(Q[j] + 4 * v, acc[v]);
  }
}

// The error's components a measurement of M = 9 (p, v, dtheta) or M = 6 (p, dtheta) values
// sees: H is these rows of the identity.
template <int M>
constexpr std::array<int, M> measuredComponents() {
  if constexpr (M == 9) return {0, 1, 2, 3, 4, 5, 6, 7, 8};
  else return {0, 1, 2, 6, 7, 8};
}

// The Kalman update's covariance part on the arrays, for P exactly symmetric (H P is then
// columns sel of P): S = H P H' + R by its Cholesky factor (false when S is not positive
// definite or the innovation's squared Mahalanobis length y' S^-1 y is above gate), the gain
// K' = S^-1 H P by substitutions on its rows, e = K y, and the Joseph form,
// X = (I - K H) P = P - K H P, then P = X (I - K H)' + K R K' = X - (X H' - K R) K', of which
// the lower triangle is formed and mirrored. Eigen's LLT solves of these shapes go through
// its general triangular solver and GEMM.
template <int M>
CONI_EST_INLINE bool kalmanUpdateArraysBody(double* p, const double* y, const double* r2, double gate, double* e) {
  constexpr int n = kErrorSize, ld = 16;
  constexpr std::array<int, M> sel = measuredComponents<M>();
  double L[M][M], inverse[M];  // S = L L', L lower; the inverses of its diagonal
#pragma GCC unroll 9
  for (int a = 0; a < M; ++a)
#pragma GCC unroll 9
    for (int b = 0; b <= a; ++b) L[a][b] = p[sel[a] + n * sel[b]] + (a == b ? r2[a] : 0.0);
#pragma GCC unroll 9
  for (int j = 0; j < M; ++j) {
    double d = L[j][j];
#pragma GCC unroll 9
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    inverse[j] = 1.0 / d;
    L[j][j] = d;
#pragma GCC unroll 9
    for (int i = j + 1; i < M; ++i) {
      double x = L[i][j];
#pragma GCC unroll 9
      for (int k = 0; k < j; ++k) x -= L[i][k] * L[j][k];
      L[i][j] = x * inverse[j];
    }
  }
  double w[M];  // L^-1 y: its squared length is y' S^-1 y
  double d2 = 0.0;
#pragma GCC unroll 9
  for (int a = 0; a < M; ++a) {
    double x = y[a];
#pragma GCC unroll 9
    for (int k = 0; k < a; ++k) x -= L[a][k] * w[k];
    w[a] = x * inverse[a];
    d2 += w[a] * w[a];
  }
  if (!(d2 <= gate)) return false;
  // K' = L'^-1 L^-1 H P, row m of it a column of K, by substitutions on its rows.
  alignas(32) double Kt[M][ld];
#pragma GCC unroll 9
  for (int m = 0; m < M; ++m) {
    v4 row[4];
    loadColumn(p + n * sel[m], row);
#pragma GCC unroll 9
    for (int k = 0; k < m; ++k) {
      const v4 a = broadcast(L[m][k]);
      for (int v = 0; v < 4; ++v) row[v] -= a * load(Kt[k] + 4 * v);
    }
    for (int v = 0; v < 4; ++v) kernels::store(Kt[m] + 4 * v, row[v] * broadcast(inverse[m]));
  }
  v4 correction[4] = {broadcast(0.0), broadcast(0.0), broadcast(0.0), broadcast(0.0)};
#pragma GCC unroll 9
  for (int m = M - 1; m >= 0; --m) {
    v4 row[4];
    for (int v = 0; v < 4; ++v) row[v] = load(Kt[m] + 4 * v);
#pragma GCC unroll 9
    for (int k = m + 1; k < M; ++k) {
      const v4 a = broadcast(L[k][m]);
      for (int v = 0; v < 4; ++v) row[v] -= a * load(Kt[k] + 4 * v);
    }
    const v4 a = broadcast(y[m]);
    for (int v = 0; v < 4; ++v) {
      row[v] *= broadcast(inverse[m]);
      kernels::store(Kt[m] + 4 * v, row[v]);
      correction[v] += a * row[v];
    }
  }
  alignas(32) double e_padded[ld];
  for (int v = 0; v < 4; ++v) kernels::store(e_padded + 4 * v, correction[v]);
  for (int i = 0; i < n; ++i) e[i] = e_padded[i];
  // X = P - K H P, column j = P(:, j) - sum_m K(:, m) P(sel_m, j).
  alignas(32) double X[n][ld];
  for (int j = 0; j < n; ++j) {
    v4 acc[4];
    loadColumn(p + n * j, acc);
#pragma GCC unroll 9
    for (int m = 0; m < M; ++m) {
      const v4 a = broadcast(p[sel[m] + n * j]);
      for (int v = 0; v < 4; ++v) acc[v] -= a * load(Kt[m] + 4 * v);
    }
    for (int v = 0; v < 4; ++v) kernels::store(X[j] + 4 * v, acc[v]);
  }
  // Y = X H' - K R, column m = X(:, sel_m) - K(:, m) r2_m; P = X - Y K', column j from row j.
  alignas(32) double Y[M][ld];
#pragma GCC unroll 9
  for (int m = 0; m < M; ++m)
    for (int v = 0; v < 4; ++v)
      kernels::store(Y[m] + 4 * v, load(X[sel[m]] + 4 * v) - broadcast(r2[m]) * load(Kt[m] + 4 * v));
  alignas(32) double Q[n][ld];
  lowerColumns<M, 0, 4>(X, Y, Kt, Q);
  lowerColumns<M, 4, 8>(X, Y, Kt, Q);
  lowerColumns<M, 8, 12>(X, Y, Kt, Q);
  lowerColumns<M, 12, 15>(X, Y, Kt, Q);
  mirrorLower(Q, p);
  return true;
}

CONI_EST_INLINE bool kalmanUpdate9Body(double* p, const double* y, const double* r2, double gate, double* e) {
  return kalmanUpdateArraysBody<9>(p, y, r2, gate, e);
}
CONI_EST_INLINE bool kalmanUpdate6Body(double* p, const double* y, const double* r2, double gate, double* e) {
  return kalmanUpdateArraysBody<6>(p, y, r2, gate, e);
}

CONI_EST_VARIANTS(bool, kalmanUpdate9, (double* p, const double* y, const double* r2, double gate, double* e),
                  (p, y, r2, gate, e))
CONI_EST_VARIANTS(bool, kalmanUpdate6, (double* p, const double* y, const double* r2, double gate, double* e),
                  (p, y, r2, gate, e))

// Every entry of a 15 x 15 array finite: x 0 is a zero (of either sign) for a finite x and NaN
// for an infinite or NaN one, and sums of zeros stay 0. One pass without branches, where
// Eigen's allFinite compares each value; with FMA each vector of four is one instruction
// (x 0 + acc, the load folded into it).
CONI_EST_INLINE bool finiteArrayBody(const double* p) {
  const v4 zero = broadcast(0.0);
  v4 acc[4] = {zero, zero, zero, zero};
#pragma GCC unroll 56
  for (int i = 0; i < 56; ++i) acc[i % 4] += load(p + 4 * i) * zero;
  const v4 both = (acc[0] + acc[1]) + (acc[2] + acc[3]);
  const double last = p[kErrorSize * kErrorSize - 1];
  return (both[0] + both[1]) + (both[2] + both[3]) + (last - last) == 0.0;
}

CONI_EST_VARIANTS(bool, finiteArray, (const double* p), (p))

// P = J P J' for J = I + E on the block (rows R, columns C), R and C groups of three (the same
// or disjoint), P exactly symmetric in and out: J P changes rows R only, by E times rows C,
// which are columns R and C (P symmetric): four-double vectors. (J P) J' then changes
// columns R only, outside rows R the mirror of the rows just formed; the block R x R is
// formed as (J P)_RR + (J P)_RC E' and its lower triangle mirrored. E column-major.
template <int R, int C>
CONI_EST_INLINE void transformBlockBody(double* p, const double* E) {
  constexpr int n = kErrorSize;
  v4 from[3][4];
  for (int c = 0; c < 3; ++c) loadColumn(p + n * (C + c), from[c]);
  alignas(32) double rows[3][16];  // (J P)(R + a, :)
  for (int a = 0; a < 3; ++a) {
    v4 acc[4];
    loadColumn(p + n * (R + a), acc);
    for (int c = 0; c < 3; ++c) {
      const v4 e = broadcast(E[a + 3 * c]);
      for (int v = 0; v < 4; ++v) acc[v] += e * from[c][v];
    }
    for (int v = 0; v < 4; ++v) kernels::store(rows[a] + 4 * v, acc[v]);
  }
  double block[3][3];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b <= a; ++b)
      block[a][b] = rows[a][R + b] + rows[a][C] * E[b] + rows[a][C + 1] * E[b + 3] + rows[a][C + 2] * E[b + 6];
  for (int a = 0; a < 3; ++a) {
    double* column = p + n * (R + a);
    for (int v = 0; v < 3; ++v) kernels::store(column + 4 * v, load(rows[a] + 4 * v));
    kernels::storeTail(column + 12, load(rows[a] + 12));
#pragma GCC unroll 15
    for (int j = 0; j < n; ++j)
      if (j < R || j >= R + 3) p[R + a + n * j] = rows[a][j];
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b <= a; ++b) p[R + a + n * (R + b)] = p[R + b + n * (R + a)] = block[a][b];
}

CONI_EST_INLINE void rateJumpBlockBody(double* p, const double* E) { transformBlockBody<3, 0>(p, E); }
CONI_EST_INLINE void attitudeBlockBody(double* p, const double* E) { transformBlockBody<6, 6>(p, E); }
CONI_EST_VARIANTS(void, rateJumpBlock, (double* p, const double* E), (p, E))
CONI_EST_VARIANTS(void, attitudeBlock, (double* p, const double* E), (p, E))

}  // namespace

void propagateCovariance(const ErrorMatrix& Phi, ErrorMatrix& P) { propagateCovarianceArrays(Phi.data(), P.data(), P.data()); }

void propagateCovariance(const ErrorMatrix& Phi, const ErrorMatrix& from, ErrorMatrix& to) {
  propagateCovarianceArrays(Phi.data(), from.data(), to.data());
}

bool kalmanUpdate(FilterState& s, ErrorMatrix& P, bool with_velocity, const Eigen::Matrix<double, 9, 1>& y,
                  const Eigen::Matrix<double, 9, 1>& r2, double gate) {
  ErrorVector e;
  const bool updated = with_velocity ? kalmanUpdate9(P.data(), y.data(), r2.data(), gate, e.data())
                                     : kalmanUpdate6(P.data(), y.data(), r2.data(), gate, e.data());
  if (!updated) return false;
  // The error is now about the corrected attitude: e' = G e, G = I - [dtheta / 2]x on its block.
  const Eigen::Matrix3d E = -0.5 * skew(e.segment<3>(6));
  attitudeBlock(P.data(), E.data());
  s = inject(s, e);
  return true;
}

void followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump) {
  // v = R_NW (tdot_B - tdot_N) - Omega x p: a step in Omega is a step -jump x p in v, and
  // the error's too: J = I + E with E = -[jump]x in the (v, p) block.
  const Eigen::Vector3d p = s.x.segment<3>(0);
  s.x.segment<3>(3) -= jump.cross(p);
  const Eigen::Matrix3d E = -skew(jump);
  rateJumpBlock(P.data(), E.data());
}

bool finiteFilter(const FilterState& s, const ErrorMatrix& P) {
  if (!finiteArray(P.data())) return false;
  double sum = 0.0;
  for (int i = 0; i < mpc::kStateSize; ++i) sum += s.x(i) - s.x(i);
  for (int i = 0; i < 3; ++i) sum += (s.bias_N_mps2(i) - s.bias_N_mps2(i)) + (s.world_bias_N_mps2(i) - s.world_bias_N_mps2(i));
  return sum == 0.0;
}

FilterState inject(const FilterState& state, const ErrorVector& e) {
  FilterState out = state;
  out.x.segment<6>(0) += e.segment<6>(0);
  const Eigen::Quaterniond q = (fromWxyz(state.x.segment<4>(6)) * quaternionFromRotationVector(e.segment<3>(6))).normalized();
  out.x.segment<4>(6) = toWxyz(q);
  out.bias_N_mps2 += e.segment<3>(9);
  out.world_bias_N_mps2 += e.segment<3>(12);
  return out;
}

ErrorVector errorBetween(const FilterState& from, const FilterState& to) {
  ErrorVector e;
  e.segment<6>(0) = to.x.segment<6>(0) - from.x.segment<6>(0);
  e.segment<3>(6) = rotationVectorFromQuaternion(fromWxyz(from.x.segment<4>(6)).conjugate() * fromWxyz(to.x.segment<4>(6)));
  e.segment<3>(9) = to.bias_N_mps2 - from.bias_N_mps2;
  e.segment<3>(12) = to.world_bias_N_mps2 - from.world_bias_N_mps2;
  return e;
}

double chiSquareCdf(int dof, double x) {
  if (!(x > 0.0)) return 0.0;
  if (std::isinf(x)) return 1.0;
  // The regularised lower incomplete gamma P(dof / 2, x / 2) in closed form for integer dof:
  // even dof = 2m: 1 - e^-y sum_{i<m} y^i / i!; odd dof = 2m + 1: erf(sqrt y) - e^-y sum_{i<m} y^(i+1/2) / Gamma(i + 3/2).
  const double y = 0.5 * x;
  double sum = 0.0;
  if (dof % 2 == 0) {
    double term = 1.0;
    for (int i = 0; i < dof / 2; ++i) {
      sum += term;
      term *= y / (i + 1);
    }
    return std::max(0.0, 1.0 - std::exp(-y) * sum);
  }
  double term = std::sqrt(y) / (0.5 * std::sqrt(std::numbers::pi));  // y^(1/2) / Gamma(3/2)
  for (int i = 0; i < dof / 2; ++i) {
    sum += term;
    term *= y / (i + 1.5);
  }
  return std::max(0.0, std::erf(std::sqrt(y)) - std::exp(-y) * sum);
}

double chiSquareQuantile(int dof, double probability) {
  double low = 0.0, high = dof + 20.0 * std::sqrt(2.0 * dof) + 50.0;
  while (chiSquareCdf(dof, high) < probability && high < 1e6) high *= 2.0;
  for (int i = 0; i < 200 && high - low > 1e-13 * high; ++i) {
    const double middle = 0.5 * (low + high);
    (chiSquareCdf(dof, middle) < probability ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

}  // namespace coni::estimation
