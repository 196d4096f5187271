#pragma once
// The multiplicative EKF's pieces on the relative model (docs/estimator.md): the nominal
// state (mpc's x = [p, v, q_NB], a specific-force bias b constant in N and one b_W constant
// in W, both expressed in N), its 15-value error state e = [dp, dv, dtheta, db, db_W] with
// q = q_hat (x) exp(dtheta) (the attitude error in B), one
// prediction step with its transition matrix and the covariance's propagation, the Kalman
// update, the error's injection, and the gate's quantile.
#include <Eigen/Core>

#include "coni/mpc/relative_model.hpp"

namespace coni::estimation {

inline constexpr int kErrorSize = 15;
using ErrorVector = Eigen::Matrix<double, kErrorSize, 1>;
using ErrorMatrix = Eigen::Matrix<double, kErrorSize, kErrorSize>;

struct FilterState {
  mpc::StateVector x = mpc::RelativeState{}.toVector();      // [p_N, v_N, q_NB (w, x, y, z)], q unit
  Eigen::Vector3d bias_N_mps2 = Eigen::Vector3d::Zero();     // f_measured = f_true + b + b_W, in N; b constant in N
  // The part constant in W (drag in a steady wind), in N: it turns as db_W/dt = -Omega x b_W.
  Eigen::Vector3d world_bias_N_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d totalBias() const { return bias_N_mps2 + world_bias_N_mps2; }
};

// One step of h_s: mpc::discreteStep (one RK4 step, u held, Omega + beta t) on the frame
// with f replaced by f - b - b_W (b_W at mid-step), and b_W turned by exp(-[Omega h]x) with
// Omega at mid-step. With Phi, d(e after)/d(e before): the exact RK4 sensitivity of mpc
// mapped into error coordinates for p, v, dtheta; the bias columns by the trapezoid rule on
// the v columns (an O(h^3) approximation, exact for a frame that does not rotate).
FilterState predictStep(const FilterState& state, const mpc::InputVector& u, const mpc::FrameMotion& frame, double h_s,
                        ErrorMatrix* Phi = nullptr);

// P = Phi P Phi' for a Phi as predictStep makes it (dtheta independent of p, v and the
// biases, the bias rows the identity and the turn of b_W), by its blocks: the same to
// round-off as the dense product, and exactly symmetric.
void propagateCovariance(const ErrorMatrix& Phi, ErrorMatrix& P);
// The same from one covariance into another (`to` = Phi `from` Phi'; they may be one).
void propagateCovariance(const ErrorMatrix& Phi, const ErrorMatrix& from, ErrorMatrix& to);

// One Kalman update by a measurement of p, v and the attitude (with_velocity; y and r2 the
// innovation and its variances in that order) or of p and the attitude (the first six of y
// and r2), in the Joseph form, the error then re-expressed about the corrected attitude.
// P exactly symmetric in and out. False, changing nothing, when H P H' + R is not positive
// definite or the innovation's squared Mahalanobis length is above gate.
bool kalmanUpdate(FilterState& s, ErrorMatrix& P, bool with_velocity, const Eigen::Matrix<double, 9, 1>& y,
                  const Eigen::Matrix<double, 9, 1>& r2, double gate);

// A step `jump` in the frame's Omega: v = R_NW (tdot_B - tdot_N) - Omega x p follows by
// -jump x p, and P by J P J', J the identity with -[jump]x in its (v, p) block. P exactly
// symmetric in and out.
void followRateJump(FilterState& s, ErrorMatrix& P, const Eigen::Vector3d& jump);

// Every value of the filter finite: its state, both biases, the covariance.
bool finiteFilter(const FilterState& s, const ErrorMatrix& P);

// state (+) e: p, v, b, b_W added, q_hat (x) exp(dtheta), renormalised.
FilterState inject(const FilterState& state, const ErrorVector& e);
// The e with inject(from, e) == to (dtheta the shortest rotation).
ErrorVector errorBetween(const FilterState& from, const FilterState& to);

// The chi-square distribution with `dof` in [1, 30] degrees of freedom: its CDF, and the
// x with cdf(x) = probability (probability in (0, 1)), by bisection to round-off.
double chiSquareCdf(int dof, double x);
double chiSquareQuantile(int dof, double probability);

}  // namespace coni::estimation
