#include "coni/estimation/error_state.hpp"

#include <cmath>
#include <numbers>

#include "coni/common/rotation.hpp"
#include "coni/mpc/kernel_isa.hpp"

namespace coni::estimation {

FilterState predictStep(const FilterState& state, const mpc::InputVector& u, const mpc::FrameMotion& frame, double h_s,
                        ErrorMatrix* Phi) {
  // b_W turns with W as seen from N: over the step, the rotation by -Omega h (Omega at mid-step).
  const Eigen::Vector3d omega_mid = frame.rate_N_radps + 0.5 * h_s * frame.angular_accel_N_radps2;
  const Eigen::Matrix3d turn = quaternionFromRotationVector(-h_s * omega_mid).toRotationMatrix();
  const Eigen::Matrix3d half_turn = quaternionFromRotationVector(-0.5 * h_s * omega_mid).toRotationMatrix();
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
    Eigen::Matrix<double, 9, mpc::kStateSize> outA;
    outA.topRows<6>() = A.topRows<6>();
    outA.bottomRows<3>().noalias() = out_q.lazyProduct(A.bottomRows<4>());
    Eigen::Matrix<double, 9, 9> M;
    M.leftCols<6>() = outA.leftCols<6>();
    M.rightCols<3>().noalias() = outA.rightCols<4>().lazyProduct(in_q);
    Phi->setZero();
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

// Built twice, as mpc's hot kernels are (coni/mpc/kernel_isa.hpp): for AVX2 and FMA and for
// the baseline x86-64, the variant mpc::kernelIsa() names taken at each call.
__attribute__((always_inline)) inline void propagateCovarianceBody(const ErrorMatrix& Phi, ErrorMatrix& P) {
  // Phi = [M C; 0 D], D = diag(I, turn): only its first nine rows and the turn block of its
  // last three are not the identity. Written on the column-major arrays: at 15 x 15 Eigen's
  // general product spends more on packing than on the arithmetic, and its coefficient-based
  // one does not vectorise over blocks nine rows tall.
  // Columns are padded to 16 rows (four AVX2 vectors) so that the loops run whole vectors.
  constexpr int n = kErrorSize, ld = 16;
  const double* phi = Phi.data();
  double* p = P.data();
  alignas(32) double Y[n * ld];  // Phi P, by columns
  for (int j = 0; j < n; ++j) {
    // Rows 0-11 of Phi P in one pass over Phi's columns (rows 9-11 of Phi are [0 I 0]: they
    // reproduce P's rows exactly, and are taken from P below all the same).
    double y[12] = {};
    for (int k = 0; k < n; ++k) {
      const double a = p[k + n * j];
#pragma GCC unroll 12
      for (int r = 0; r < 12; ++r) y[r] += phi[r + n * k] * a;
    }
    for (int r = 0; r < 9; ++r) Y[r + ld * j] = y[r];
    for (int r = 9; r < 12; ++r) Y[r + ld * j] = p[r + n * j];
    for (int r = 12; r < n; ++r)
      Y[r + ld * j] = phi[r + n * 12] * p[12 + n * j] + phi[r + n * 13] * p[13 + n * j] + phi[r + n * 14] * p[14 + n * j];
    Y[15 + ld * j] = 0.0;
  }
  // P = Y Phi', symmetric: whole columns, of which the lower triangle is kept and mirrored.
  for (int j = 0; j < n; ++j) {
    alignas(32) double column[ld] = {};
    if (j < 9) {
      for (int k = 0; k < n; ++k) {
        const double a = phi[j + n * k];
#pragma GCC unroll 16
        for (int i = 0; i < ld; ++i) column[i] += Y[i + ld * k] * a;
      }
    } else if (j < 12) {
      for (int i = 0; i < ld; ++i) column[i] = Y[i + ld * j];
    } else {
      for (int k = 12; k < n; ++k) {
        const double a = phi[j + n * k];
#pragma GCC unroll 16
        for (int i = 0; i < ld; ++i) column[i] += Y[i + ld * k] * a;
      }
    }
    for (int i = j; i < n; ++i) {
      p[i + n * j] = column[i];
      p[j + n * i] = column[i];
    }
  }
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
__attribute__((target("avx2,fma"), noinline)) void propagateCovarianceAvx2Fma(const ErrorMatrix& Phi, ErrorMatrix& P) {
  propagateCovarianceBody(Phi, P);
}
__attribute__((noinline)) void propagateCovarianceBaseline(const ErrorMatrix& Phi, ErrorMatrix& P) {
  propagateCovarianceBody(Phi, P);
}
#else
void propagateCovarianceAvx2Fma(const ErrorMatrix& Phi, ErrorMatrix& P) { propagateCovarianceBody(Phi, P); }
void propagateCovarianceBaseline(const ErrorMatrix& Phi, ErrorMatrix& P) { propagateCovarianceBody(Phi, P); }
#endif

}  // namespace

void propagateCovariance(const ErrorMatrix& Phi, ErrorMatrix& P) {
  if (mpc::kernelIsa() == mpc::KernelIsa::kAvx2Fma) propagateCovarianceAvx2Fma(Phi, P);
  else propagateCovarianceBaseline(Phi, P);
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
