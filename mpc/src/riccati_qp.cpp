#include "coni/mpc/riccati_qp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "small_kernels.hpp"

namespace coni::mpc {

void QpSolution::resize(int horizon) {
  dx.assign(horizon + 1, StateVector::Zero());
  du.assign(horizon, InputVector::Zero());
  costate.assign(horizon + 1, StateVector::Zero());
  bound_multiplier.assign(horizon, InputVector::Zero());
  active.resize(horizon, BoundSet{0, 0, 0, 0});
}

namespace {

using namespace kernels;
constexpr int nx = kStateSize, nu = kInputSize;

// One stage of the Riccati recursion: the cost-to-go P, p (P kept as padded columns) and the
// affine policy du = K dx + k (K kept as padded rows). A state is padded to 12, three 4-wide
// vectors; the stage kernel's working layout of [A B] has 16 columns (see statePosition).
struct alignas(32) Stage {
  double P[kStateSize][12];
  double p[12];
  double K[kInputSize][12];
  double k[kInputSize];
};

// The columns of [A B] in the stage's working layout: the ones the relative model leaves
// decoupled from q (p, v and T: q_next depends on none of them, so their rows 6-9 are
// zero) first, in vectors 0-1, then q and w in vectors 2-3; 7 and 15 are padding.
constexpr int statePosition(int c) { return c < 6 ? c : c + 2; }
constexpr int inputPosition(int j) { return j == 0 ? 6 : 11 + j; }

// N = Pn [A B] (rows), Cv = [A B]' v and the rows of the upper triangle of S = [A B]' N (in
// the working layout) that the inputs' block H needs (T from column 4 on, w from 12 on),
// first, so that the factorisation's long chain of dependent operations can start while
// the states' rows are formed. kDecoupled: rows 6-9 of the decoupled columns are zero, so
// the S rows of those columns need only N's rows 0-5, and N's rows 6-9 are needed only in
// vectors 2-3.
template <bool kDecoupled>
CONI_INLINE void inputProducts(const double (*C)[16], const double (*Pn)[12], const double* v, double (*N)[16],
                               double (*S)[16], double* Cv) {
  constexpr int R = kDecoupled ? 6 : nx;  // rows of C that the decoupled columns need
  const double* Cm = opaque(C[0]);  // C as stored, not the transposes' registers
#pragma GCC unroll 10
  for (int i = 0; i < nx; ++i) {  // one broadcast of Pn(i, j) for the whole row
    const double* row = opaque(Pn[i]);
    const bool full = i < 6 || !kDecoupled;
    v4 acc[4] = {};
#pragma GCC unroll 10
    for (int j = 0; j < nx; ++j) {
      const v4 a = broadcast(row[j]);
      if (full && j < R) acc[0] += a * load(Cm + 16 * j), acc[1] += a * load(Cm + 16 * j + 4);
      acc[2] += a * load(Cm + 16 * j + 8);
      acc[3] += a * load(Cm + 16 * j + 12);
    }
    if (full) store(N[i], acc[0]), store(N[i] + 4, acc[1]);
    store(N[i] + 8, acc[2]);
    store(N[i] + 12, acc[3]);
  }
  combination<2, R>(Cv, nullptr, v, 1, C[0], 16);
  combination<2, nx>(Cv + 8, nullptr, v, 1, C[0] + 8, 16);
  // S(a, :) = [A B](:, a)' N, columns from a's group of four on.
  const double* Nv = opaque(N[0]);
  combination<3, R>(S[6] + 4, nullptr, opaque(&C[0][6]), 16, Nv + 4, 16);
  for (int a = 12; a < 15; ++a) combination<1, nx>(S[a] + 12, nullptr, opaque(&C[0][a]), 16, Nv + 12, 16);
}

// The rest of S's upper triangle: the states' rows.
template <bool kDecoupled>
CONI_INLINE void stateProducts(const double (*C)[16], const double (*N)[16], double (*S)[16]) {
  constexpr int R = kDecoupled ? 6 : nx;
  const double* Nv = opaque(N[0]);
  for (int a = 0; a < 4; ++a) combination<4, R>(S[a], nullptr, opaque(&C[0][a]), 16, Nv, 16);
  for (int a = 4; a < 6; ++a) combination<3, R>(S[a] + 4, nullptr, opaque(&C[0][a]), 16, Nv + 4, 16);
  for (int a = 8; a < 12; ++a) combination<2, nx>(S[a] + 8, nullptr, opaque(&C[0][a]), 16, Nv + 8, 16);
}

// One step of the Riccati recursion, from the cost-to-go Pn, pn of stage k + 1 to stage k:
//   H = R + B'Pn B,  G = B'Pn A,  g = r + B'(Pn d + pn),  with the working set's inputs fixed;
//   H = L L' (a 4 x 4 Cholesky),  Lg = L^-1 G,  K = -L'^-1 Lg,  k = -H^-1 g,
//   P = Q + A'Pn A - Lg'Lg,  p = q + A'(Pn d + pn) + G'k.
// The Schur complement form of the plain cost-to-go of the affine policy (equal in exact
// arithmetic; tests/test_fast_kernels.cpp holds the two to round-off), with the symmetric
// products formed once: S = [A B]' Pn [A B], one triangle.
template <bool kAvx>
CONI_INLINE void riccatiStageBody(const QpStage& s, const BoundSet& active, const double (*Pn)[12], const double* pn,
                                  double (*P)[12], double* p, double (*K)[12], double* k) {
  // Rows of [A B] in the working layout, zero-padded. A and B are column-major: in AVX2
  // each group of four columns (one vector of a row) is transposed in 4 x 4 register
  // blocks, rows 0-3, 4-7 and 6-9 (of the last, rows 8-9 are kept); in the baseline each
  // row's vector is gathered from memory (see transpose4).
  alignas(32) double C[nx][16];
  const double* A = s.A.data();
  const double* B = s.B.data();
  const v4 zero4 = broadcast(0.0);
  // The relative model's structure: q_next depends on neither p, v nor T, so rows 6-9 of
  // those columns of [A B] are zero; checked, not assumed (a NaN is not zero).
  bool decoupled = true;
  auto group = [&](int g, const double* c0, const double* c1, const double* c2, const double* c3) CONI_INLINE_LAMBDA {
    if constexpr (kAvx) {
      typedef long long m4 __attribute__((vector_size(32)));
#pragma GCC unroll 3
      for (int rows = 0; rows < 3; ++rows) {
        const int r = rows == 2 ? 6 : 4 * rows;
        v4 a0 = load(c0 + r), a1 = load(c1 + r), a2 = c2 ? load(c2 + r) : zero4, a3 = c3 ? load(c3 + r) : zero4;
        if (r == 6 && g < 2) {
          const m4 nonzero = (a0 != zero4) | (a1 != zero4) | (a2 != zero4) | (a3 != zero4);
          decoupled = decoupled && (nonzero[0] | nonzero[1] | nonzero[2] | nonzero[3]) == 0;
        }
        transpose4<kAvx>(a0, a1, a2, a3);
        if (r < 6) store(C[r] + 4 * g, a0), store(C[r + 1] + 4 * g, a1);
        store(C[r + 2] + 4 * g, a2);
        store(C[r + 3] + 4 * g, a3);
      }
    } else {
#pragma GCC unroll 10
      for (int i = 0; i < nx; ++i) {
        const double e2 = c2 ? c2[i] : 0.0, e3 = c3 ? c3[i] : 0.0;
        if (i >= 6 && g < 2) decoupled = decoupled && c0[i] == 0.0 && c1[i] == 0.0 && e2 == 0.0 && e3 == 0.0;
        store(C[i] + 4 * g, v4{c0[i], c1[i], e2, e3});
      }
    }
  };
  group(0, A, A + nx, A + 2 * nx, A + 3 * nx);
  group(1, A + 4 * nx, A + 5 * nx, B, nullptr);
  group(2, A + 6 * nx, A + 7 * nx, A + 8 * nx, A + 9 * nx);
  group(3, B + nx, B + 2 * nx, B + 3 * nx, nullptr);
  alignas(32) double v[12];  // Pn d + pn
  combination<3, nx>(v, pn, s.d.data(), 1, Pn[0], 12);
  alignas(32) double N[nx][16], S[16][16], Cv[16];
  if (decoupled) inputProducts<true>(C, Pn, v, N, S, Cv);
  else inputProducts<false>(C, Pn, v, N, S, Cv);

  double H[nu][nu], g[nu];
#pragma GCC unroll 4
  for (int j = 0; j < nu; ++j) {
#pragma GCC unroll 4
    for (int l = 0; l <= j; ++l) H[j][l] = H[l][j] = s.R(j, l) + S[inputPosition(l)][inputPosition(j)];
    g[j] = s.r(j) + Cv[inputPosition(j)];
  }
  if (active[0] != 0 || active[1] != 0 || active[2] != 0 || active[3] != 0) {
    // Inputs in the working set are fixed at their bounds: their rows become du_j = bound,
    // and their known values move to the free rows' right-hand side.
    double fixed[nu];
    for (int j = 0; j < nu; ++j) fixed[j] = active[j] == 0 ? 0.0 : (active[j] < 0 ? s.lower(j) : s.upper(j));
    for (int j = 0; j < nu; ++j) {
      if (active[j] == 0) continue;
      for (int i = 0; i < nu; ++i) g[i] += H[i][j] * fixed[j];
    }
    for (int j = 0; j < nu; ++j) {
      if (active[j] == 0) continue;
      for (int i = 0; i < nu; ++i) H[i][j] = H[j][i] = 0.0;
      H[j][j] = 1.0;
      g[j] = -fixed[j];
    }
  }
  // H = L L' (with the reciprocals of L's diagonal: one division a column) and y = L^-1 g.
  double L[nu][nu], inverse[nu], y[nu];
#pragma GCC unroll 4
  for (int j = 0; j < nu; ++j) {
    double diagonal = H[j][j];
#pragma GCC unroll 4
    for (int l = 0; l < j; ++l) diagonal -= L[j][l] * L[j][l];
    L[j][j] = std::sqrt(diagonal);
    inverse[j] = 1.0 / L[j][j];
#pragma GCC unroll 4
    for (int i = j + 1; i < nu; ++i) {
      double value = H[i][j];
#pragma GCC unroll 4
      for (int l = 0; l < j; ++l) value -= L[i][l] * L[j][l];
      L[i][j] = value * inverse[j];
    }
    double value = g[j];
#pragma GCC unroll 4
    for (int l = 0; l < j; ++l) value -= L[j][l] * y[l];
    y[j] = value * inverse[j];
  }

  if (decoupled) stateProducts<true>(C, N, S);
  else stateProducts<false>(C, N, S);
  // S's lower triangle from its upper one, so that it is exactly symmetric (the diagonal
  // blocks' lower entries were computed in another order; row 7 is padding: zero).
  for (int c = 1; c < 4; ++c) store(S[7] + 4 * c, zero4);
  if constexpr (kAvx) {
    auto symmetrise = [&](int I) CONI_INLINE_LAMBDA {  // diagonal block I
      const v4 r1 = load(S[4 * I + 1] + 4 * I), r2 = load(S[4 * I + 2] + 4 * I), r3 = load(S[4 * I + 3] + 4 * I);
      v4 t0 = load(S[4 * I] + 4 * I), t1 = r1, t2 = r2, t3 = r3;
      transpose4<kAvx>(t0, t1, t2, t3);
      store(S[4 * I + 1] + 4 * I, CONI_SHUFFLE(t1, r1, 0, 5, 6, 7));
      store(S[4 * I + 2] + 4 * I, CONI_SHUFFLE(t2, r2, 0, 1, 6, 7));
      store(S[4 * I + 3] + 4 * I, CONI_SHUFFLE(t3, r3, 0, 1, 2, 7));
    };
    symmetrise(0);
    symmetrise(1);
    symmetrise(2);
    auto mirror = [&](int I, int J) CONI_INLINE_LAMBDA {  // block (J, I), J > I, from block (I, J)
      v4 b0 = load(S[4 * I] + 4 * J), b1 = load(S[4 * I + 1] + 4 * J), b2 = load(S[4 * I + 2] + 4 * J), b3 = load(S[4 * I + 3] + 4 * J);
      transpose4<kAvx>(b0, b1, b2, b3);
      store(S[4 * J] + 4 * I, b0);
      store(S[4 * J + 1] + 4 * I, b1);
      store(S[4 * J + 2] + 4 * I, b2);
      store(S[4 * J + 3] + 4 * I, b3);
    };
    mirror(0, 1);
    mirror(0, 2);
    mirror(0, 3);
    mirror(1, 2);
    mirror(1, 3);
    mirror(2, 3);
  } else {
    for (int b = 1; b < 15; ++b)
      for (int a = 0; a < b; ++a) S[b][a] = S[a][b];
  }
  // A row of the working layout (its state columns) in the state's order, padded with zeros.
  auto stateOrder = [&](const double* row, v4& o0, v4& o1, v4& o2) CONI_INLINE_LAMBDA {
    o0 = load(row);
    if constexpr (kAvx) {
      const v4 w1 = load(row + 4), w2 = load(row + 8);
      o1 = CONI_SHUFFLE(w1, w2, 0, 1, 4, 5);
      o2 = CONI_SHUFFLE(w2, zero4, 2, 3, 4, 5);
    } else {
      o1 = v4{row[4], row[5], row[8], row[9]};
      o2 = v4{row[10], row[11], 0.0, 0.0};
    }
  };
  alignas(32) double G[nu][12], Gw[nu][12];  // G, and G with the working set's rows zeroed
  for (int j = 0; j < nu; ++j) {
    v4 o0, o1, o2;
    stateOrder(S[inputPosition(j)], o0, o1, o2);
    store(G[j], o0);
    store(G[j] + 4, o1);
    store(G[j] + 8, o2);
    if (active[j] != 0) o0 = o1 = o2 = zero4;
    store(Gw[j], o0);
    store(Gw[j] + 4, o1);
    store(Gw[j] + 8, o2);
  }
  // Lg = L^-1 Gw, forward; then K = -L'^-1 Lg and k = -L'^-1 y, backward; in registers.
  alignas(32) double Lg[nu][12];
#pragma GCC unroll 4
  for (int j = 0; j < nu; ++j) {
    v4 row[3] = {load(Gw[j]), load(Gw[j] + 4), load(Gw[j] + 8)};  // Gw_j - sum_{l<j} L_jl Lg_l
#pragma GCC unroll 4
    for (int l = 0; l < j; ++l) {
      const v4 a = broadcast(L[j][l]);
      for (int c4 = 0; c4 < 3; ++c4) row[c4] -= a * load(Lg[l] + 4 * c4);
    }
    const v4 scale = broadcast(inverse[j]);
    for (int c4 = 0; c4 < 3; ++c4) store(Lg[j] + 4 * c4, scale * row[c4]);
  }
#pragma GCC unroll 4
  for (int j = nu - 1; j >= 0; --j) {
    v4 row[3] = {load(Lg[j]), load(Lg[j] + 4), load(Lg[j] + 8)};  // Lg_j - sum_{l>j} L_lj Z_l
    double value = y[j];
#pragma GCC unroll 4
    for (int l = j + 1; l < nu; ++l) {  // K_l, k_l hold -Z_l, -z_l already
      const v4 a = broadcast(L[l][j]);
      for (int c4 = 0; c4 < 3; ++c4) row[c4] += a * load(K[l] + 4 * c4);
      value += L[l][j] * k[l];
    }
    const v4 negative_inverse = broadcast(-inverse[j]);
    for (int c4 = 0; c4 < 3; ++c4) store(K[j] + 4 * c4, negative_inverse * row[c4]);
    k[j] = -value * inverse[j];
  }
  // P = Q + S_xx - Lg'Lg (exactly symmetric: each entry's terms in one order), p = q + A'v + G'k.
  const double* Q = s.Q.data();  // symmetric: its columns are its rows
#pragma GCC unroll 10
  for (int b = 0; b < nx; ++b) {
    v4 o0, o1, o2;
    stateOrder(S[statePosition(b)], o0, o1, o2);
    v4 acc[3] = {load(Q + nx * b) + o0, load(Q + nx * b + 4) + o1, v4{Q[nx * b + 8], Q[nx * b + 9], 0.0, 0.0} + o2};
#pragma GCC unroll 4
    for (int l = 0; l < nu; ++l) {
      const v4 a = broadcast(Lg[l][b]);
      for (int c4 = 0; c4 < 3; ++c4) acc[c4] -= a * load(Lg[l] + 4 * c4);
    }
    for (int c4 = 0; c4 < 3; ++c4) store(P[b] + 4 * c4, acc[c4]);
  }
  {
    v4 o0, o1, o2;
    stateOrder(Cv, o0, o1, o2);
    const double* q = s.q.data();
    v4 acc[3] = {load(q) + o0, load(q + 4) + o1, v4{q[8], q[9], 0.0, 0.0} + o2};
    for (int l = 0; l < nu; ++l) {
      const v4 a = broadcast(k[l]);
      for (int c4 = 0; c4 < 3; ++c4) acc[c4] += a * load(G[l] + 4 * c4);
    }
    for (int c4 = 0; c4 < 3; ++c4) store(p + 4 * c4, acc[c4]);
  }
}

CONI_KERNEL_VARIANTS_ISA(riccatiStage,
                     (const QpStage& s, const BoundSet& active, const double (*Pn)[12], const double* pn, double (*P)[12],
                      double* p, double (*K)[12], double* k),
                     (s, active, Pn, pn, P, p, K, k))

// The EQP's solution from the policies: du = K dx + k, dx_next = A dx + B du + d, and the
// costates lambda = P dx + p.
template <bool kAvx>
CONI_INLINE void forwardPassBody(const QpProblem& problem, const Stage* stages, StateVector* dx, InputVector* du,
                                 StateVector* costate) {
  const int N = problem.horizon();
  alignas(32) double x[12] = {}, next[12];
  copy<nx>(x, problem.dx0.data());
  for (int k = 0; k <= N; ++k) {
    const Stage& st = stages[k];
    dx[k] = Eigen::Map<const StateVector>(x);
    combination<3, nx>(next, st.p, x, 1, st.P[0], 12);
    costate[k] = Eigen::Map<const StateVector>(next);
    if (k == N) break;
    const QpStage& s = problem.stages[k];
    // u = k + K x: each row's products four-wide, then summed (short dependency chains: the
    // pass is a chain through the horizon).
    double u[nu];
    const v4 x0 = load(x), x1 = load(x + 4), x2 = load(x + 8);  // x[10], x[11] and K's columns 10-11 are 0
    for (int j = 0; j < nu; ++j) {
      const v4 t = load(st.K[j]) * x0 + load(st.K[j] + 4) * x1 + load(st.K[j] + 8) * x2;
      u[j] = st.k[j] + ((t[0] + t[1]) + (t[2] + t[3]));
    }
    du[k] = Eigen::Map<const InputVector>(u);
    // x_next = d + A x + B u in three vectors, rows 0-3, 4-7 and 6-9 (rows 6 and 7 come out
    // the same in both, the same operations in the same order).
    const double* A = s.A.data();
    const double* B = s.B.data();
    v4 n0 = load(s.d.data()), n1 = load(s.d.data() + 4), n2 = load(s.d.data() + 6);
#pragma GCC unroll 10
    for (int c = 0; c < nx; ++c) {
      const v4 a = broadcast(x[c]);
      n0 += a * load(A + nx * c), n1 += a * load(A + nx * c + 4), n2 += a * load(A + nx * c + 6);
    }
#pragma GCC unroll 4
    for (int c = 0; c < nu; ++c) {
      const v4 a = broadcast(u[c]);
      n0 += a * load(B + nx * c), n1 += a * load(B + nx * c + 4), n2 += a * load(B + nx * c + 6);
    }
    store(x, n0);
    store(x + 4, n1);
    // x[10], x[11] stay 0. In AVX2 the stores do not overlap, so that the next stage's
    // four-wide loads of x are each forwarded from one store.
    if constexpr (kAvx) store(x + 8, CONI_SHUFFLE(n2, broadcast(0.0), 2, 3, 4, 5));
    else store(x + 6, n2);
  }
}

CONI_KERNEL_VARIANTS_ISA(forwardPass,
                     (const QpProblem& problem, const Stage* stages, StateVector* dx, InputVector* du, StateVector* costate),
                     (problem, stages, dx, du, costate))

}  // namespace

struct RiccatiQpSolver::Workspace {
  std::vector<Stage> stages;                     // N + 1
  std::vector<StateVector> eqp_dx, eqp_costate;  // the EQP's solution, N + 1
  std::vector<InputVector> eqp_du;               // N
  // The primal-dual method's next working set, and its best iterate (fewest KKT
  // violations), where the primal method takes over after the least-index rule.
  std::vector<BoundSet> next_active, best_active;  // N
  std::vector<InputVector> best_du;                // N

  // The equality-constrained QP with the working set's inputs fixed at their bounds; the
  // recursion of stages above `first_stale` is kept from the last call (their working set
  // is unchanged). Returns the stages it recomputed.
  int solveWithWorkingSet(const QpProblem& problem, const std::vector<BoundSet>& active, int first_stale) {
    const int N = problem.horizon();
    if (first_stale >= N) {
      Stage& last = stages[N];
      for (int b = 0; b < nx; ++b) {
        for (int a = 0; a < nx; ++a) last.P[b][a] = problem.stages[N].Q(a, b);
        last.P[b][10] = last.P[b][11] = 0.0;
        last.p[b] = problem.stages[N].q(b);
      }
      last.p[10] = last.p[11] = 0.0;
      first_stale = N - 1;
    }
    for (int k = first_stale; k >= 0; --k) {
      Stage& st = stages[k];
      riccatiStage(problem.stages[k], active[k], stages[k + 1].P, stages[k + 1].p, st.P, st.p, st.K, st.k);
    }
    forwardPass(problem, stages.data(), eqp_dx.data(), eqp_du.data(), eqp_costate.data());
    return first_stale + 1;
  }

  // The primal active-set method from a feasible point: solution.du with its dx if
  // `have_point`, else du = 0 (its dx formed only if needed), and a working set that holds
  // there. Returns whether it ended at an EQP optimum (its multipliers known).
  bool primalActiveSet(const QpProblem& problem, QpSolution& solution, const QpSettings& settings, QpInfo& info,
                       bool have_point, int first_stale);
  enum class PrimalDualEnd { kOptimum, kStalled, kNoOptimum };
  // The primal-dual active-set method from the working set in solution.active. kOptimum:
  // the solution is the last EQP's (kSolved, or kMaxIterations at the cap).
  PrimalDualEnd primalDual(const QpProblem& problem, QpSolution& solution, const QpSettings& settings, QpInfo& info);
  // After the least-index rule: the primal method's feasible start from the best iterate.
  void projectBest(const QpProblem& problem, QpSolution& solution) const;
};

RiccatiQpSolver::RiccatiQpSolver() : workspace_(std::make_unique<Workspace>()) {}
RiccatiQpSolver::RiccatiQpSolver(int horizon) : RiccatiQpSolver() { resize(horizon); }
RiccatiQpSolver::RiccatiQpSolver(const RiccatiQpSolver& other)
    : workspace_(std::make_unique<Workspace>(other.workspace_ ? *other.workspace_ : Workspace{})) {}
RiccatiQpSolver::RiccatiQpSolver(RiccatiQpSolver&& other) noexcept = default;
RiccatiQpSolver& RiccatiQpSolver::operator=(const RiccatiQpSolver& other) {
  if (this != &other) *this = RiccatiQpSolver(other);
  return *this;
}
RiccatiQpSolver& RiccatiQpSolver::operator=(RiccatiQpSolver&& other) noexcept = default;
RiccatiQpSolver::~RiccatiQpSolver() = default;

void RiccatiQpSolver::resize(int horizon) {
  if (!workspace_) workspace_ = std::make_unique<Workspace>();  // a moved-from solver
  workspace_->stages.resize(horizon + 1);
  workspace_->eqp_dx.resize(horizon + 1);
  workspace_->eqp_costate.resize(horizon + 1);
  workspace_->eqp_du.resize(horizon);
  workspace_->next_active.resize(horizon);
  workspace_->best_active.resize(horizon);
  workspace_->best_du.resize(horizon);
}

namespace {

// Whether any input of a stage is in the working set: the four entries as one word (most
// stages have none, and the active-set loops ask at every stage).
bool anyActive(const BoundSet& set) {
  static_assert(sizeof(BoundSet) == sizeof(std::uint32_t));
  std::uint32_t word;
  std::memcpy(&word, set.data(), sizeof word);
  return word != 0;
}

// max |grad L| (QpSolution's L) at the solution: the dx rows of every stage and the du rows.
double stationarityResidual(const QpProblem& problem, const QpSolution& solution) {
  const int N = problem.horizon();
  double worst = 0.0;
  for (int k = 0; k <= N; ++k) {
    const QpStage& s = problem.stages[k];
    StateVector gradient_x = s.Q.lazyProduct(solution.dx[k]) + s.q - solution.costate[k];
    if (k < N) {
      gradient_x += s.A.transpose().lazyProduct(solution.costate[k + 1]);
      const InputVector gradient_u = s.R.lazyProduct(solution.du[k]) + s.r +
                                     s.B.transpose().lazyProduct(solution.costate[k + 1]) + solution.bound_multiplier[k];
      worst = std::max(worst, gradient_u.cwiseAbs().maxCoeff());
    }
    worst = std::max(worst, gradient_x.cwiseAbs().maxCoeff());
  }
  return worst;
}

}  // namespace

namespace {

// The cost's gradient in du_k at an EQP's solution, R du + r + B'lambda_{k+1}: -y where the
// input is fixed (QpSolution's L), 0 where it is free.
InputVector inputGradient(const QpStage& s, const InputVector& du, const StateVector& next_costate) {
  return s.R.lazyProduct(du) + s.r + s.B.transpose().lazyProduct(next_costate);
}

}  // namespace

bool RiccatiQpSolver::Workspace::primalActiveSet(const QpProblem& problem, QpSolution& solution, const QpSettings& settings,
                                                 QpInfo& info, bool have_point, int first_stale) {
  const int N = problem.horizon();
  bool at_optimum = false;  // the point is the last EQP's solution, its multipliers known
  info.status = QpStatus::kMaxIterations;
  while (info.iterations < settings.max_iterations) {
    ++info.iterations;
    ++info.primal_iterations;
    info.riccati_stages += solveWithWorkingSet(problem, solution.active, first_stale);
    first_stale = -1;
    if (!eqp_dx[N].allFinite()) {
      info.status = QpStatus::kNonFinite;
      return false;
    }
    // Step from the current point towards the EQP solution, as far as the bounds allow.
    double step = 1.0;
    int block_stage = -1, block_input = -1;
    std::int8_t block_side = 0;
    for (int k = 0; k < N; ++k) {
      const QpStage& s = problem.stages[k];
      for (int j = 0; j < kInputSize; ++j) {
        if (solution.active[k][j] != 0) continue;
        const double from = solution.du[k](j), to = eqp_du[k](j), delta = to - from;
        if (to < s.lower(j) && delta < 0.0) {
          const double limit = (s.lower(j) - from) / delta;
          if (limit < step) step = limit, block_stage = k, block_input = j, block_side = -1;
        } else if (to > s.upper(j) && delta > 0.0) {
          const double limit = (s.upper(j) - from) / delta;
          if (limit < step) step = limit, block_stage = k, block_input = j, block_side = +1;
        }
      }
    }
    step = std::max(0.0, step);
    if (!have_point && block_stage < 0) {
      // The first EQP's solution is feasible: the point moves all the way, to it (the
      // start's dx are not needed).
      for (int k = 0; k < N; ++k) solution.du[k] = eqp_du[k];
      for (int k = 0; k <= N; ++k) solution.dx[k] = eqp_dx[k];
    } else {
      if (!have_point) {
        // dx at du = 0 follows from the dynamics alone.
        solution.dx[0] = problem.dx0;
        for (int k = 0; k < N; ++k) solution.dx[k + 1] = problem.stages[k].A.lazyProduct(solution.dx[k]) + problem.stages[k].d;
      }
      for (int k = 0; k < N; ++k) solution.du[k] += step * (eqp_du[k] - solution.du[k]);
      for (int k = 0; k <= N; ++k) solution.dx[k] += step * (eqp_dx[k] - solution.dx[k]);
    }
    have_point = true;
    if (block_stage >= 0) {
      solution.active[block_stage][block_input] = block_side;
      first_stale = block_stage;
      solution.du[block_stage](block_input) = block_side < 0 ? problem.stages[block_stage].lower(block_input)
                                                             : problem.stages[block_stage].upper(block_input);
      at_optimum = false;
      continue;
    }
    // At the EQP optimum: every working-set multiplier must have the right sign.
    for (int k = 0; k <= N; ++k) solution.costate[k] = eqp_costate[k];
    at_optimum = true;
    double worst = -settings.multiplier_tolerance, wrong_sign = 0.0;
    int worst_stage = -1, worst_input = -1;
    for (int k = 0; k < N; ++k) {
      const BoundSet& set = solution.active[k];
      InputVector& y = solution.bound_multiplier[k];
      if (!anyActive(set)) {  // no multipliers here
        y.setZero();
        continue;
      }
      const InputVector gradient = inputGradient(problem.stages[k], solution.du[k], eqp_costate[k + 1]);
      for (int j = 0; j < kInputSize; ++j) {
        if (set[j] == 0) {
          y(j) = 0.0;
          continue;
        }
        y(j) = -gradient(j);
        // At a lower bound the cost must rise with du_j (gradient >= 0); at an upper, fall.
        const double multiplier = set[j] < 0 ? gradient(j) : -gradient(j);
        wrong_sign = std::max(wrong_sign, -multiplier);
        if (multiplier < worst) worst = multiplier, worst_stage = k, worst_input = j;
      }
    }
    info.wrong_sign_multiplier = wrong_sign;
    if (worst_stage < 0) {
      info.status = QpStatus::kSolved;
      break;
    }
    solution.active[worst_stage][worst_input] = 0;
    first_stale = worst_stage;
  }
  return at_optimum;
}

RiccatiQpSolver::Workspace::PrimalDualEnd RiccatiQpSolver::Workspace::primalDual(const QpProblem& problem, QpSolution& solution,
                                                                                const QpSettings& settings, QpInfo& info) {
  const int N = problem.horizon();
  std::vector<BoundSet>& active = solution.active;
  // The warm start is only a guess, so any entry will do, except one that would fix an input
  // at a bound that is no bound (kQpInfinity): the EQP's numbers would be of its size.
  for (int k = 0; k < N; ++k) {
    if (!anyActive(active[k])) continue;
    const QpStage& s = problem.stages[k];
    for (int j = 0; j < kInputSize; ++j)
      if ((active[k][j] < 0 && s.lower(j) <= -kQpInfinity) || (active[k][j] > 0 && s.upper(j) >= kQpInfinity)) active[k][j] = 0;
  }
  int first_stale = N;  // a new problem: every stage, and the terminal cost
  int fewest = std::numeric_limits<int>::max(), since_fewest = 0;
  info.status = QpStatus::kMaxIterations;
  while (info.iterations < settings.max_iterations) {
    ++info.iterations;
    info.riccati_stages += solveWithWorkingSet(problem, active, first_stale);
    if (!eqp_dx[N].allFinite()) {
      info.status = QpStatus::kNonFinite;
      return PrimalDualEnd::kNoOptimum;
    }
    // The new working set from this EQP's solution: a free input beyond a bound is fixed at
    // it, a fixed one whose multiplier has the wrong sign is freed. The multipliers of the
    // set as it was are kept for the solution.
    int violations = 0, last_changed = -1;
    double wrong_sign = 0.0;
    for (int k = 0; k < N; ++k) {
      const QpStage& s = problem.stages[k];
      const BoundSet& set = active[k];
      BoundSet& next = next_active[k];
      next = set;
      InputVector& y = solution.bound_multiplier[k];
      y.setZero();
      if (!anyActive(set)) {
        // No multipliers here, and most such stages violate no bound: the four inputs' eight
        // comparisons at once, without a branch each.
        const double* du = eqp_du[k].data();
        const double* lo = s.lower.data();
        const double* up = s.upper.data();
        const bool outside = (du[0] < lo[0]) | (du[0] > up[0]) | (du[1] < lo[1]) | (du[1] > up[1]) | (du[2] < lo[2]) |
                             (du[2] > up[2]) | (du[3] < lo[3]) | (du[3] > up[3]);
        if (!outside) continue;
        for (int j = 0; j < kInputSize; ++j) {
          if (du[j] < lo[j]) next[j] = -1, ++violations;
          else if (du[j] > up[j]) next[j] = +1, ++violations;
        }
        last_changed = k;
        continue;
      }
      const InputVector gradient = inputGradient(s, eqp_du[k], eqp_costate[k + 1]);
      for (int j = 0; j < kInputSize; ++j) {
        if (set[j] == 0) continue;
        y(j) = -gradient(j);
        // At a lower bound the cost must rise with du_j (gradient >= 0); at an upper, fall.
        const double multiplier = set[j] < 0 ? gradient(j) : -gradient(j);
        wrong_sign = std::max(wrong_sign, -multiplier);
        if (multiplier < -settings.multiplier_tolerance) next[j] = 0;
      }
      for (int j = 0; j < kInputSize; ++j) {
        if (set[j] != 0) continue;
        if (eqp_du[k](j) < s.lower(j)) next[j] = -1;
        else if (eqp_du[k](j) > s.upper(j)) next[j] = +1;
      }
      for (int j = 0; j < kInputSize; ++j)
        if (next[j] != set[j]) ++violations, last_changed = k;
    }
    info.wrong_sign_multiplier = wrong_sign;
    if (violations == 0 || info.iterations == settings.max_iterations) {
      // Optimal (the EQP's solution is feasible and every multiplier has its sign), or out
      // of iterations: the solution is this EQP's.
      // Whole arrays of plain doubles: one copy each, not one a stage.
      static_assert(sizeof(StateVector) == nx * sizeof(double) && sizeof(InputVector) == nu * sizeof(double));
      std::memcpy(solution.du.front().data(), eqp_du.front().data(), N * sizeof(InputVector));
      std::memcpy(solution.dx.front().data(), eqp_dx.front().data(), (N + 1) * sizeof(StateVector));
      std::memcpy(solution.costate.front().data(), eqp_costate.front().data(), (N + 1) * sizeof(StateVector));
      if (violations == 0) info.status = QpStatus::kSolved;
      return PrimalDualEnd::kOptimum;
    }
    if (violations < fewest) {
      fewest = violations;
      since_fewest = 0;
      for (int k = 0; k < N; ++k) best_active[k] = active[k], best_du[k] = eqp_du[k];
    } else {
      ++since_fewest;
    }
    if (since_fewest >= settings.stall_iterations) {
      // Stalled: Murty's least-index rule, until a new least count or its budget is spent.
      if (since_fewest - settings.stall_iterations >= settings.least_index_iterations) return PrimalDualEnd::kStalled;
      ++info.least_index_iterations;
      int k = 0;  // violations > 0: some entry changes
      while (next_active[k] == active[k]) ++k;
      int j = 0;
      while (next_active[k][j] == active[k][j]) ++j;
      active[k][j] = next_active[k][j];
      first_stale = k;
      continue;
    }
    active.swap(next_active);  // both N long: no allocation
    first_stale = last_changed;
  }
  return PrimalDualEnd::kNoOptimum;  // max_iterations of 0
}

void RiccatiQpSolver::Workspace::projectBest(const QpProblem& problem, QpSolution& solution) const {
  // The best iterate's inputs clipped to the bounds (a feasible point whatever the QP), its
  // working set and the bounds the clipping reached (they hold there), its dx by the dynamics.
  const int N = problem.horizon();
  solution.dx[0] = problem.dx0;
  for (int k = 0; k < N; ++k) {
    const QpStage& s = problem.stages[k];
    InputVector& du = solution.du[k];
    BoundSet& set = solution.active[k];
    set = best_active[k];
    du = best_du[k];
    for (int j = 0; j < kInputSize; ++j) {
      if (set[j] != 0) du(j) = set[j] < 0 ? s.lower(j) : s.upper(j);
      else if (du(j) <= s.lower(j)) du(j) = s.lower(j), set[j] = -1;
      else if (du(j) >= s.upper(j)) du(j) = s.upper(j), set[j] = +1;
    }
    solution.dx[k + 1] = s.A.lazyProduct(solution.dx[k]) + s.B.lazyProduct(du) + s.d;
  }
}

QpInfo RiccatiQpSolver::solve(const QpProblem& problem, QpSolution& solution, const QpSettings& settings) {
  const int N = problem.horizon();
  if (!workspace_ || static_cast<int>(workspace_->stages.size()) != N + 1) resize(N);
  if (static_cast<int>(solution.du.size()) != N || static_cast<int>(solution.dx.size()) != N + 1 ||
      static_cast<int>(solution.costate.size()) != N + 1)
    solution.resize(N);
  Workspace& w = *workspace_;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  QpInfo info;
  info.stationarity_residual = info.wrong_sign_multiplier = kNaN;  // until an EQP optimum is reached
  bool at_optimum = false;
  if (settings.method == QpMethod::kPrimalActiveSet) {
    // The start du = 0; keep only working-set entries whose bound is active there.
    const double tight = settings.warm_start_bound_tolerance;
    for (int k = 0; k < N; ++k) {
      solution.du[k].setZero();
      if (!anyActive(solution.active[k])) continue;
      for (int j = 0; j < kInputSize; ++j) {
        const std::int8_t a = solution.active[k][j];
        if ((a < 0 && std::abs(problem.stages[k].lower(j)) > tight) || (a > 0 && std::abs(problem.stages[k].upper(j)) > tight))
          solution.active[k][j] = 0;
      }
    }
    at_optimum = w.primalActiveSet(problem, solution, settings, info, false, N);
  } else {
    const Workspace::PrimalDualEnd end = w.primalDual(problem, solution, settings, info);
    at_optimum = end == Workspace::PrimalDualEnd::kOptimum;
    if (end == Workspace::PrimalDualEnd::kStalled) {
      w.projectBest(problem, solution);
      info.wrong_sign_multiplier = kNaN;  // the primal method's own, once it reaches an EQP optimum
      at_optimum = w.primalActiveSet(problem, solution, settings, info, true, N);
    }
  }
  if (!at_optimum) info.wrong_sign_multiplier = kNaN;
  else if (settings.compute_residual_on_exit) info.stationarity_residual = stationarityResidual(problem, solution);
  return info;
}

}  // namespace coni::mpc
