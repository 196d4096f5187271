#include "coni/minco/minco.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

// The algebra, per piece of duration T with boundary values s = (p0, v0, a0, p1, v1, a1) on
// one axis: the quintic Hermite
//   c3 = 10 (p1 - p0) / T^3 - (6 v0 + 4 v1) / T^2 - (3 a0 - a1) / (2 T)
//   c4 = 15 (p0 - p1) / T^4 + (8 v0 + 7 v1) / T^3 + (3 a0 - 2 a1) / (2 T^2)
//   c5 =  6 (p1 - p0) / T^5 - 3 (v0 + v1) / T^4 + (a1 - a0) / (2 T^3)
// has jerk energy E = s' Q s, and Q s is (-crackle, snap, -jerk) at the start and
// (crackle, -snap, jerk) at the end (crackle = 120 c5). Q's entry in (row j, column k)
// scales as T^-(5 - o_j - o_k), o = 0, 1, 2 for p, v, a, so dQ/dT = -(5 - o_j - o_k) Q / T.
// Stationarity in the unknown joint (v, a) is K x + B y = 0 with K = the (v, a) rows and
// columns of the summed Q's: block tridiagonal, symmetric positive definite.

namespace coni::minco {
namespace {

// The (v, a) x (v, a) blocks of Q: start-start, end-end, start rows x end columns.
struct PieceBlocks {
  double ss_vv, ss_va, ss_aa, ee_vv, ee_va, ee_aa, se_vv, se_va, se_av, se_aa;
};

inline PieceBlocks blocksOf(double T) {
  const double i1 = 1.0 / T, i2 = i1 * i1, i3 = i2 * i1;
  return {192.0 * i3, 36.0 * i2, 9.0 * i1, 192.0 * i3, -36.0 * i2, 9.0 * i1, 168.0 * i3, -24.0 * i2, 24.0 * i2, -3.0 * i1};
}

// Hermite coefficients c3, c4, c5 of one axis.
inline void hermite(double T, double p0, double v0, double a0, double p1, double v1, double a1, double& c3, double& c4,
                    double& c5) {
  const double i1 = 1.0 / T, i2 = i1 * i1, i3 = i2 * i1, i4 = i3 * i1, i5 = i4 * i1;
  const double dp = p1 - p0;
  c3 = 10.0 * dp * i3 - (6.0 * v0 + 4.0 * v1) * i2 - (1.5 * a0 - 0.5 * a1) * i1;
  c4 = -15.0 * dp * i4 + (8.0 * v0 + 7.0 * v1) * i3 + (1.5 * a0 - a1) * i2;
  c5 = 6.0 * dp * i5 - 3.0 * (v0 + v1) * i4 + 0.5 * (a1 - a0) * i3;
}

// Q s from the Hermite coefficients: (p0, v0, a0, p1, v1, a1) rows.
inline void qTimes(double T, double c3, double c4, double c5, double u[6]) {
  u[0] = -120.0 * c5;
  u[1] = 24.0 * c4;
  u[2] = -6.0 * c3;
  u[3] = 120.0 * c5;
  u[4] = -(24.0 * c4 + 120.0 * c5 * T);
  u[5] = 6.0 * c3 + (24.0 * c4 + 60.0 * c5 * T) * T;
}

}  // namespace

Eigen::Vector3d evaluatePiece(const Eigen::Matrix<double, 6, 3>& c, double tau, int order) {
  // d^order/dt^order of sum_j c_j t^j = sum_{j >= order} j!/(j-order)! c_j t^(j-order), by Horner.
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  for (int j = 5; j >= order; --j) {
    double falling = 1.0;
    for (int k = 0; k < order; ++k) falling *= j - k;
    value = value * tau + falling * c.row(j).transpose();
  }
  return value;
}

Trajectory::Trajectory(std::vector<double> durations, Eigen::MatrixX3d coefficients)
    : durations_(std::move(durations)), coefficients_(std::move(coefficients)) {
  if (coefficients_.rows() != 6 * static_cast<Eigen::Index>(durations_.size()))
    throw std::invalid_argument("Trajectory: " + std::to_string(coefficients_.rows()) + " coefficient rows for " +
                                std::to_string(durations_.size()) + " pieces");
  double start = 0.0;
  for (double duration : durations_) {
    starts_.push_back(start);
    start += duration;
  }
}

int Trajectory::pieceAt(double t_s) const {
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), t_s);
  return std::max(0, static_cast<int>(it - starts_.begin()) - 1);
}

Eigen::Vector3d Trajectory::evaluate(double t_s, int order) const {
  const double t = std::clamp(t_s, 0.0, duration());
  const int piece = pieceAt(t);
  return evaluatePiece(pieceCoefficients(piece), std::min(t - starts_[piece], durations_[piece]), order);
}

void MinimumJerk::prepare(int pieces, bool periodic, const Eigen::VectorXd& durations) {
  if (pieces < (periodic ? 2 : 1) || durations.size() != pieces)
    throw std::invalid_argument("MinimumJerk: " + std::to_string(durations.size()) + " durations for " +
                                std::to_string(pieces) + " pieces" + (periodic ? " (a lap needs two or more)" : ""));
  for (int i = 0; i < pieces; ++i)
    if (!(durations(i) > 0.0)) throw std::invalid_argument("MinimumJerk: duration " + std::to_string(i) + " is not > 0");
  if (pieces != pieces_) {  // sizes change only with the number of pieces: no allocation otherwise
    p_.resize(3, pieces + 1);
    v_.resize(3, pieces + 1);
    a_.resize(3, pieces + 1);
    coefficients_.resize(6 * pieces, 3);
    inverse_pivot_.assign(pieces + 1, Block{});
    multiplier_.assign(pieces + 1, Block{});
    upper_.assign(pieces + 1, Block{});
    border_.assign(pieces + 1, Block{});
    work_.assign(6 * (pieces + 1), 0.0);
  }
  pieces_ = pieces;
  periodic_ = periodic;
  durations_ = durations;
}

void MinimumJerk::factorize() {
  const int m = pieces_, n = m - 1;  // chain joints 1..n
  auto inverse = [](const Block& s) {
    const double inv_det = 1.0 / (s.a * s.d - s.b * s.c);
    return Block{s.d * inv_det, -s.b * inv_det, -s.c * inv_det, s.a * inv_det};
  };
  for (int j = 1; j <= n; ++j) {
    const PieceBlocks left = blocksOf(durations_(j - 1)), right = blocksOf(durations_(j));
    Block s{left.ee_vv + right.ss_vv, left.ee_va + right.ss_va, left.ee_va + right.ss_va, left.ee_aa + right.ss_aa};
    upper_[j] = Block{right.se_vv, right.se_va, right.se_av, right.se_aa};  // K(j, j + 1)
    if (j > 1) {
      // M = B^T S^-1 of the previous joint; S -= M B.
      const Block& B = upper_[j - 1];
      const Block& Si = inverse_pivot_[j - 1];
      Block M{B.a * Si.a + B.c * Si.c, B.a * Si.b + B.c * Si.d, B.b * Si.a + B.d * Si.c, B.b * Si.b + B.d * Si.d};
      multiplier_[j] = M;
      s.a -= M.a * B.a + M.b * B.c;
      s.b -= M.a * B.b + M.b * B.d;
      s.c -= M.c * B.a + M.d * B.c;
      s.d -= M.c * B.b + M.d * B.d;
    }
    inverse_pivot_[j] = inverse(s);
  }
  if (!periodic_) return;
  // The seam (joint 0) couples to joint 1 through piece 0 and to joint n through piece n.
  const PieceBlocks first = blocksOf(durations_(0)), last = blocksOf(durations_(m - 1));
  const Block c1{first.se_vv, first.se_av, first.se_va, first.se_aa};  // K(1, 0): the end-start block of piece 0
  const Block cn{last.se_vv, last.se_va, last.se_av, last.se_aa};      // K(n, 0): the start-end block of piece n
  double* z = work_.data();  // border columns: 2 rows x 2 columns per joint
  std::fill(work_.begin(), work_.end(), 0.0);
  auto add = [&](int j, const Block& c) {
    z[4 * j + 0] += c.a, z[4 * j + 1] += c.b, z[4 * j + 2] += c.c, z[4 * j + 3] += c.d;
  };
  add(1, c1);
  add(n, cn);
  Block c_sum_1{z[4], z[5], z[6], z[7]}, c_sum_n{z[4 * n], z[4 * n + 1], z[4 * n + 2], z[4 * n + 3]};
  // Z = K_chain^-1 C, two columns.
  for (int j = 2; j <= n; ++j) {
    const Block& M = multiplier_[j];
    for (int col = 0; col < 2; ++col) {
      z[4 * j + col] -= M.a * z[4 * (j - 1) + col] + M.b * z[4 * (j - 1) + 2 + col];
      z[4 * j + 2 + col] -= M.c * z[4 * (j - 1) + col] + M.d * z[4 * (j - 1) + 2 + col];
    }
  }
  for (int j = n; j >= 1; --j) {
    double y[4] = {z[4 * j], z[4 * j + 1], z[4 * j + 2], z[4 * j + 3]};
    if (j < n) {
      const Block& B = upper_[j];
      for (int col = 0; col < 2; ++col) {
        y[col] -= B.a * z[4 * (j + 1) + col] + B.b * z[4 * (j + 1) + 2 + col];
        y[2 + col] -= B.c * z[4 * (j + 1) + col] + B.d * z[4 * (j + 1) + 2 + col];
      }
    }
    const Block& Si = inverse_pivot_[j];
    for (int col = 0; col < 2; ++col) {
      z[4 * j + col] = Si.a * y[col] + Si.b * y[2 + col];
      z[4 * j + 2 + col] = Si.c * y[col] + Si.d * y[2 + col];
    }
  }
  for (int j = 1; j <= n; ++j) border_[j] = Block{z[4 * j], z[4 * j + 1], z[4 * j + 2], z[4 * j + 3]};
  // Schur complement S0 = D0 - C^T Z (C nonzero at joints 1 and n; the same joint when n = 1).
  Block s0{first.ss_vv + last.ee_vv, first.ss_va + last.ee_va, first.ss_va + last.ee_va, first.ss_aa + last.ee_aa};
  auto subtract = [&](const Block& c, const Block& Z) {  // s0 -= c^T Z
    s0.a -= c.a * Z.a + c.c * Z.c;
    s0.b -= c.a * Z.b + c.c * Z.d;
    s0.c -= c.b * Z.a + c.d * Z.c;
    s0.d -= c.b * Z.b + c.d * Z.d;
  };
  subtract(c_sum_1, border_[1]);
  if (n > 1) subtract(c_sum_n, border_[n]);
  seam_inverse_ = inverse(s0);
  // Keep C's blocks for the solves: in multiplier_[0] (joint 1's) and upper_[0] (joint n's).
  multiplier_[0] = c_sum_1;
  upper_[0] = n > 1 ? c_sum_n : Block{};
}

void MinimumJerk::solveJoints(double* x) const {
  // x: 6 per joint, (v rows: 3 axes, a rows: 3 axes).
  const int m = pieces_, n = m - 1;
  for (int j = 2; j <= n; ++j) {
    const Block& M = multiplier_[j];
    double* xj = x + 6 * j;
    const double* xp = x + 6 * (j - 1);
    for (int k = 0; k < 3; ++k) {
      xj[k] -= M.a * xp[k] + M.b * xp[3 + k];
      xj[3 + k] -= M.c * xp[k] + M.d * xp[3 + k];
    }
  }
  for (int j = n; j >= 1; --j) {
    double* xj = x + 6 * j;
    double y[6] = {xj[0], xj[1], xj[2], xj[3], xj[4], xj[5]};
    if (j < n) {
      const Block& B = upper_[j];
      const double* xn = x + 6 * (j + 1);
      for (int k = 0; k < 3; ++k) {
        y[k] -= B.a * xn[k] + B.b * xn[3 + k];
        y[3 + k] -= B.c * xn[k] + B.d * xn[3 + k];
      }
    }
    const Block& Si = inverse_pivot_[j];
    for (int k = 0; k < 3; ++k) {
      xj[k] = Si.a * y[k] + Si.b * y[3 + k];
      xj[3 + k] = Si.c * y[k] + Si.d * y[3 + k];
    }
  }
  if (!periodic_) return;
  // Seam: x0 = S0^-1 (r0 - C^T y), then x_chain = y - Z x0.
  double r0[6] = {x[0], x[1], x[2], x[3], x[4], x[5]};
  auto subtract = [&](const Block& c, const double* y) {  // r0 -= c^T y
    for (int k = 0; k < 3; ++k) {
      r0[k] -= c.a * y[k] + c.c * y[3 + k];
      r0[3 + k] -= c.b * y[k] + c.d * y[3 + k];
    }
  };
  subtract(multiplier_[0], x + 6);
  if (n > 1) subtract(upper_[0], x + 6 * n);
  const Block& S = seam_inverse_;
  for (int k = 0; k < 3; ++k) {
    x[k] = S.a * r0[k] + S.b * r0[3 + k];
    x[3 + k] = S.c * r0[k] + S.d * r0[3 + k];
  }
  for (int j = 1; j <= n; ++j) {
    const Block& Z = border_[j];
    double* xj = x + 6 * j;
    for (int k = 0; k < 3; ++k) {
      xj[k] -= Z.a * x[k] + Z.b * x[3 + k];
      xj[3 + k] -= Z.c * x[k] + Z.d * x[3 + k];
    }
  }
}

void MinimumJerk::buildCoefficients() {
  // The right-hand side: minus the known states' part of the stationarity conditions.
  const int m = pieces_, n = m - 1;
  double* r = work_.data();
  std::fill(work_.begin(), work_.end(), 0.0);
  for (int i = 0; i < m; ++i) {
    const double T = durations_(i), i1 = 1.0 / T, i3 = i1 * i1 * i1, i4 = i3 * i1;
    double* start = r + 6 * i;        // joint i is this piece's start
    double* end = r + 6 * (i + 1);    // joint i + 1 its end
    for (int k = 0; k < 3; ++k) {
      const double dp = p_(k, i) - p_(k, i + 1);
      start[k] -= 360.0 * dp * i4, start[3 + k] -= 60.0 * dp * i3;
      end[k] -= 360.0 * dp * i4, end[3 + k] += 60.0 * dp * i3;
    }
  }
  if (periodic_) {
    for (int k = 0; k < 6; ++k) r[k] += r[6 * m + k];  // joint m is joint 0
  } else if (n >= 1) {
    // Known head and tail velocity and acceleration couple to joints 1 and n.
    const PieceBlocks first = blocksOf(durations_(0)), last = blocksOf(durations_(m - 1));
    for (int k = 0; k < 3; ++k) {
      const double v0 = v_(k, 0), a0 = a_(k, 0), vm = v_(k, m), am = a_(k, m);
      r[6 + k] -= first.se_vv * v0 + first.se_av * a0;  // K(1, 0) = (start-end block of piece 0)^T
      r[6 + 3 + k] -= first.se_va * v0 + first.se_aa * a0;
      r[6 * n + k] -= last.se_vv * vm + last.se_va * am;
      r[6 * n + 3 + k] -= last.se_av * vm + last.se_aa * am;
    }
  }
  if (n >= 1 || periodic_) solveJoints(r);
  for (int j = periodic_ ? 0 : 1; j <= n; ++j)
    for (int k = 0; k < 3; ++k) v_(k, j) = r[6 * j + k], a_(k, j) = r[6 * j + 3 + k];
  if (periodic_) v_.col(m) = v_.col(0), a_.col(m) = a_.col(0);
  for (int i = 0; i < m; ++i) {
    const double T = durations_(i);
    for (int k = 0; k < 3; ++k) {
      double* c = coefficients_.col(k).data() + 6 * i;
      c[0] = p_(k, i);
      c[1] = v_(k, i);
      c[2] = 0.5 * a_(k, i);
      hermite(T, p_(k, i), v_(k, i), a_(k, i), p_(k, i + 1), v_(k, i + 1), a_(k, i + 1), c[3], c[4], c[5]);
    }
  }
}

void MinimumJerk::solve(const BoundaryState& head, const BoundaryState& tail, const Eigen::Matrix3Xd& waypoints,
                        const Eigen::VectorXd& durations) {
  const int m = static_cast<int>(durations.size());
  if (waypoints.cols() != m - 1)
    throw std::invalid_argument("MinimumJerk: " + std::to_string(waypoints.cols()) + " waypoints for " +
                                std::to_string(m) + " pieces");
  prepare(m, false, durations);
  p_.col(0) = head.position, v_.col(0) = head.velocity, a_.col(0) = head.acceleration;
  p_.middleCols(1, m - 1) = waypoints;
  p_.col(m) = tail.position, v_.col(m) = tail.velocity, a_.col(m) = tail.acceleration;
  factorize();
  buildCoefficients();
}

void MinimumJerk::solvePeriodic(const Eigen::Vector3d& seam_position, const Eigen::Matrix3Xd& waypoints,
                                const Eigen::VectorXd& durations) {
  const int m = static_cast<int>(durations.size());
  if (waypoints.cols() != m - 1)
    throw std::invalid_argument("MinimumJerk: " + std::to_string(waypoints.cols()) + " waypoints for " +
                                std::to_string(m) + " pieces");
  prepare(m, true, durations);
  p_.col(0) = seam_position;
  p_.middleCols(1, m - 1) = waypoints;
  p_.col(m) = seam_position;
  factorize();
  buildCoefficients();
}

Trajectory MinimumJerk::trajectory() const {
  return Trajectory(std::vector<double>(durations_.data(), durations_.data() + pieces_), coefficients_);
}

BoundaryState MinimumJerk::joint(int k) const { return {p_.col(k), v_.col(k), a_.col(k)}; }

double MinimumJerk::energy() const {
  double energy = 0.0;
  for (int i = 0; i < pieces_; ++i) {
    const double T1 = durations_(i), T2 = T1 * T1, T3 = T2 * T1, T4 = T3 * T1, T5 = T4 * T1;
    const Eigen::RowVector3d c3 = coefficients_.row(6 * i + 3), c4 = coefficients_.row(6 * i + 4),
                             c5 = coefficients_.row(6 * i + 5);
    energy += 36.0 * c3.squaredNorm() * T1 + 144.0 * c4.dot(c3) * T2 + 192.0 * c4.squaredNorm() * T3 +
              240.0 * c5.dot(c3) * T3 + 720.0 * c5.dot(c4) * T4 + 720.0 * c5.squaredNorm() * T5;
  }
  return energy;
}

void MinimumJerk::addEnergyPartials(Eigen::MatrixX3d& dF_dc, Eigen::VectorXd& dF_dT) const {
  for (int i = 0; i < pieces_; ++i) {
    const double T1 = durations_(i), T2 = T1 * T1, T3 = T2 * T1, T4 = T3 * T1, T5 = T4 * T1;
    const Eigen::RowVector3d c3 = coefficients_.row(6 * i + 3), c4 = coefficients_.row(6 * i + 4),
                             c5 = coefficients_.row(6 * i + 5);
    dF_dc.row(6 * i + 3) += 72.0 * c3 * T1 + 144.0 * c4 * T2 + 240.0 * c5 * T3;
    dF_dc.row(6 * i + 4) += 144.0 * c3 * T2 + 384.0 * c4 * T3 + 720.0 * c5 * T4;
    dF_dc.row(6 * i + 5) += 240.0 * c3 * T3 + 720.0 * c4 * T4 + 1440.0 * c5 * T5;
    // d/dT of the integral up to T is the integrand at T: the squared jerk there.
    dF_dT(i) += (6.0 * c3 + 24.0 * c4 * T1 + 60.0 * c5 * T2).squaredNorm();
  }
}

void MinimumJerk::propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT, Gradient& gradient) const {
  const int m = pieces_, n = m - 1;
  if (gradient.waypoints.cols() != m - 1) gradient.waypoints.resize(3, m - 1);
  if (gradient.durations.size() != m) gradient.durations.resize(m);
  // Explicit derivatives in every joint state (through the Hermite map) and in the durations.
  // work_ holds, per joint, (dv: 3 axes, da: 3 axes); positions go straight to the result.
  double* g = work_.data();
  std::fill(work_.begin(), work_.end(), 0.0);
  gradient.head.setZero();
  gradient.tail.setZero();
  Eigen::Matrix3Xd& gq = gradient.waypoints;
  gq.setZero();
  auto positionGradient = [&](int joint, int k) -> double& {
    if (joint == 0) return gradient.head(k, 0);
    if (joint == m) return periodic_ ? gradient.head(k, 0) : gradient.tail(k, 0);
    return gq(k, joint - 1);
  };
  for (int i = 0; i < m; ++i) {
    const double T = durations_(i), i1 = 1.0 / T, i2 = i1 * i1, i3 = i2 * i1, i4 = i3 * i1, i5 = i4 * i1;
    double explicit_T = dF_dT(i);
    double* start = g + 6 * i;
    double* end = g + 6 * (i + 1);
    for (int k = 0; k < 3; ++k) {
      const double* gc = dF_dc.col(k).data() + 6 * i;
      const double* c = coefficients_.col(k).data() + 6 * i;
      const double g3 = gc[3], g4 = gc[4], g5 = gc[5];
      positionGradient(i, k) += gc[0] - 10.0 * g3 * i3 + 15.0 * g4 * i4 - 6.0 * g5 * i5;
      start[k] += gc[1] - 6.0 * g3 * i2 + 8.0 * g4 * i3 - 3.0 * g5 * i4;
      start[3 + k] += 0.5 * gc[2] - 1.5 * g3 * i1 + 1.5 * g4 * i2 - 0.5 * g5 * i3;
      positionGradient(i + 1, k) += 10.0 * g3 * i3 - 15.0 * g4 * i4 + 6.0 * g5 * i5;
      end[k] += -4.0 * g3 * i2 + 7.0 * g4 * i3 - 3.0 * g5 * i4;
      end[3 + k] += 0.5 * g3 * i1 - g4 * i2 + 0.5 * g5 * i3;
      // dc/dT at fixed boundary states.
      const double v0 = v_(k, i), a0 = a_(k, i), v1 = v_(k, i + 1), a1 = a_(k, i + 1);
      const double dc3 = -3.0 * c[3] * i1 + (-(6.0 * v0 + 4.0 * v1) - (3.0 * a0 - a1) * T) * i3;
      const double dc4 = -4.0 * c[4] * i1 + ((8.0 * v0 + 7.0 * v1) + (3.0 * a0 - 2.0 * a1) * T) * i4;
      const double dc5 = -5.0 * c[5] * i1 + (-3.0 * (v0 + v1) - (a0 - a1) * T) * i5;
      explicit_T += g3 * dc3 + g4 * dc4 + g5 * dc5;
    }
    gradient.durations(i) = explicit_T;
  }
  // Boundary velocity and acceleration of an open trajectory are inputs: their explicit part.
  if (!periodic_) {
    for (int k = 0; k < 3; ++k) {
      gradient.head(k, 1) = g[k], gradient.head(k, 2) = g[3 + k];
      gradient.tail(k, 1) = g[6 * m + k], gradient.tail(k, 2) = g[6 * m + 3 + k];
    }
    for (int k = 0; k < 6; ++k) g[k] = 0.0, g[6 * m + k] = 0.0;
  } else {
    for (int k = 0; k < 6; ++k) g[k] += g[6 * m + k], g[6 * m + k] = 0.0;
  }
  if (n < 1 && !periodic_) return;  // one open piece: no unknown joints
  // The adjoint: lambda = K^-1 (dF/d unknowns); then subtract lambda' dR/d(known) and dR/dT.
  solveJoints(g);
  if (periodic_) for (int k = 0; k < 6; ++k) g[6 * m + k] = g[k];
  for (int i = 0; i < m; ++i) {
    const double T = durations_(i), i1 = 1.0 / T;
    const double* l0 = g + 6 * i;
    const double* l1 = g + 6 * (i + 1);
    double change = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double* c = coefficients_.col(k).data() + 6 * i;
      const double lv0 = l0[k], la0 = l0[3 + k], lv1 = l1[k], la1 = l1[3 + k];
      double c3, c4, c5, w[6], u[6];
      hermite(T, 0.0, lv0, la0, 0.0, lv1, la1, c3, c4, c5);
      qTimes(T, c3, c4, c5, w);  // Q lambda
      qTimes(T, c[3], c[4], c[5], u);  // Q s
      positionGradient(i, k) -= w[0];
      positionGradient(i + 1, k) -= w[3];
      if (!periodic_ && i == 0) gradient.head(k, 1) -= w[1], gradient.head(k, 2) -= w[2];
      if (!periodic_ && i == m - 1) gradient.tail(k, 1) -= w[4], gradient.tail(k, 2) -= w[5];
      // lambda' Q' s = -(1/T) [sum (5 - o) lambda u - (O lambda) . u - (Q lambda) . (O s)], lambda_p = 0.
      const double v0 = v_(k, i), a0 = a_(k, i), v1 = v_(k, i + 1), a1 = a_(k, i + 1);
      change += -i1 * (4.0 * lv0 * u[1] + 3.0 * la0 * u[2] + 4.0 * lv1 * u[4] + 3.0 * la1 * u[5] -
                       (w[1] * v0 + 2.0 * w[2] * a0 + w[4] * v1 + 2.0 * w[5] * a1));
    }
    gradient.durations(i) -= change;
  }
}

MinimumJerk::Gradient MinimumJerk::propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT) const {
  Gradient gradient;
  propagate(dF_dc, dF_dT, gradient);
  return gradient;
}

void MinimumJerk::energyGradient(Gradient& gradient) const {
  const int m = pieces_;
  if (gradient.waypoints.cols() != m - 1) gradient.waypoints.resize(3, m - 1);
  if (gradient.durations.size() != m) gradient.durations.resize(m);
  gradient.head.setZero();
  gradient.tail.setZero();
  gradient.waypoints.setZero();
  for (int i = 0; i < m; ++i) {
    const double T = durations_(i), i1 = 1.0 / T;
    double dT = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double* c = coefficients_.col(k).data() + 6 * i;
      double u[6];
      qTimes(T, c[3], c[4], c[5], u);
      const double p0 = p_(k, i), v0 = v_(k, i), a0 = a_(k, i), p1 = p_(k, i + 1), v1 = v_(k, i + 1), a1 = a_(k, i + 1);
      // dE/dT = s' Q' s = -(1/T) sum (5 - 2 o) s u.
      dT -= i1 * (5.0 * (p0 * u[0] + p1 * u[3]) + 3.0 * (v0 * u[1] + v1 * u[4]) + a0 * u[2] + a1 * u[5]);
      // dE/ds = 2 Q s on the known states.
      const double left = 2.0 * u[0], right = 2.0 * u[3];
      if (i == 0) gradient.head(k, 0) += left;
      else gradient.waypoints(k, i - 1) += left;
      if (i == m - 1) (periodic_ ? gradient.head(k, 0) : gradient.tail(k, 0)) += right;
      else gradient.waypoints(k, i) += right;
      if (!periodic_ && i == 0) gradient.head(k, 1) = 2.0 * u[1], gradient.head(k, 2) = 2.0 * u[2];
      if (!periodic_ && i == m - 1) gradient.tail(k, 1) = 2.0 * u[4], gradient.tail(k, 2) = 2.0 * u[5];
    }
    gradient.durations(i) = dT;
  }
}

}  // namespace coni::minco
