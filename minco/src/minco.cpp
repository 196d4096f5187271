#include "coni/minco/minco.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace coni::minco {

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

void MinimumJerk::solve(const BoundaryState& head, const BoundaryState& tail, const Eigen::Matrix3Xd& waypoints,
                        const Eigen::VectorXd& durations) {
  const int m = static_cast<int>(durations.size());
  if (m < 1 || waypoints.cols() != m - 1)
    throw std::invalid_argument("MinimumJerk: " + std::to_string(waypoints.cols()) + " waypoints for " +
                                std::to_string(m) + " pieces");
  pieces_ = m;
  durations_ = durations;
  system_.resize(6 * m, 6, 6);  // reuses its storage when the size is unchanged
  Eigen::MatrixX3d& b = coefficients_;  // the right-hand side, solved in place
  b.setZero(6 * m, 3);
  BandedMatrix& A = system_;

  // Head: p(0), v(0), a(0).
  A(0, 0) = 1.0;
  A(1, 1) = 1.0;
  A(2, 2) = 2.0;
  b.row(0) = head.position.transpose();
  b.row(1) = head.velocity.transpose();
  b.row(2) = head.acceleration.transpose();
  for (int i = 0; i < m - 1; ++i) {
    const double T1 = durations(i), T2 = T1 * T1, T3 = T2 * T1, T4 = T3 * T1, T5 = T4 * T1;
    const int r = 6 * i;
    // Optimality: jerk and snap continuous at the joint.
    A(r + 3, r + 3) = 6.0, A(r + 3, r + 4) = 24.0 * T1, A(r + 3, r + 5) = 60.0 * T2, A(r + 3, r + 9) = -6.0;
    A(r + 4, r + 4) = 24.0, A(r + 4, r + 5) = 120.0 * T1, A(r + 4, r + 10) = -24.0;
    // The waypoint, then continuity of position, velocity, acceleration.
    A(r + 5, r) = 1.0, A(r + 5, r + 1) = T1, A(r + 5, r + 2) = T2, A(r + 5, r + 3) = T3, A(r + 5, r + 4) = T4,
                A(r + 5, r + 5) = T5;
    A(r + 6, r) = 1.0, A(r + 6, r + 1) = T1, A(r + 6, r + 2) = T2, A(r + 6, r + 3) = T3, A(r + 6, r + 4) = T4,
                A(r + 6, r + 5) = T5, A(r + 6, r + 6) = -1.0;
    A(r + 7, r + 1) = 1.0, A(r + 7, r + 2) = 2.0 * T1, A(r + 7, r + 3) = 3.0 * T2, A(r + 7, r + 4) = 4.0 * T3,
                A(r + 7, r + 5) = 5.0 * T4, A(r + 7, r + 7) = -1.0;
    A(r + 8, r + 2) = 2.0, A(r + 8, r + 3) = 6.0 * T1, A(r + 8, r + 4) = 12.0 * T2, A(r + 8, r + 5) = 20.0 * T3,
                A(r + 8, r + 8) = -2.0;
    b.row(r + 5) = waypoints.col(i).transpose();
  }
  // Tail: p(T), v(T), a(T) of the last piece.
  const double T1 = durations(m - 1), T2 = T1 * T1, T3 = T2 * T1, T4 = T3 * T1, T5 = T4 * T1;
  const int r = 6 * (m - 1);
  A(r + 3, r) = 1.0, A(r + 3, r + 1) = T1, A(r + 3, r + 2) = T2, A(r + 3, r + 3) = T3, A(r + 3, r + 4) = T4,
              A(r + 3, r + 5) = T5;
  A(r + 4, r + 1) = 1.0, A(r + 4, r + 2) = 2.0 * T1, A(r + 4, r + 3) = 3.0 * T2, A(r + 4, r + 4) = 4.0 * T3,
              A(r + 4, r + 5) = 5.0 * T4;
  A(r + 5, r + 2) = 2.0, A(r + 5, r + 3) = 6.0 * T1, A(r + 5, r + 4) = 12.0 * T2, A(r + 5, r + 5) = 20.0 * T3;
  b.row(r + 3) = tail.position.transpose();
  b.row(r + 4) = tail.velocity.transpose();
  b.row(r + 5) = tail.acceleration.transpose();

  A.factorizeLU();
  A.solve(b);
}

Trajectory MinimumJerk::trajectory() const {
  return Trajectory(std::vector<double>(durations_.data(), durations_.data() + pieces_), coefficients_);
}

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
    dF_dT(i) += evaluatePiece(coefficients_.middleRows<6>(6 * i), T1, 3).squaredNorm();
  }
}

MinimumJerk::Gradient MinimumJerk::propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT) const {
  // With A c = b: dF/db = A^-T dF/dc =: G, and dF/dT_i = partial - G . (dA/dT_i) c.
  Eigen::MatrixXd G = dF_dc;
  system_.solveTransposed(G);
  const int m = pieces_;
  Gradient gradient;
  gradient.waypoints.resize(3, m - 1);
  for (int i = 0; i < m - 1; ++i) gradient.waypoints.col(i) = G.row(6 * i + 5).transpose();
  for (int k = 0; k < 3; ++k) {
    gradient.head.col(k) = G.row(k).transpose();
    gradient.tail.col(k) = G.row(6 * m - 3 + k).transpose();
  }
  gradient.durations = dF_dT;
  for (int i = 0; i < m; ++i) {
    const Eigen::Matrix<double, 6, 3> c = coefficients_.middleRows<6>(6 * i);
    const double T = durations_(i);
    const Eigen::RowVector3d velocity = evaluatePiece(c, T, 1).transpose(), acceleration = evaluatePiece(c, T, 2).transpose(),
                             jerk = evaluatePiece(c, T, 3).transpose(), snap = evaluatePiece(c, T, 4).transpose(),
                             crackle = evaluatePiece(c, T, 5).transpose();
    const int r = 6 * i;
    double change;
    if (i < m - 1) {
      // Rows of piece i: jerk and snap joints, waypoint, position, velocity, acceleration joints.
      change = G.row(r + 3).dot(snap) + G.row(r + 4).dot(crackle) + G.row(r + 5).dot(velocity) +
               G.row(r + 6).dot(velocity) + G.row(r + 7).dot(acceleration) + G.row(r + 8).dot(jerk);
    } else {
      change = G.row(r + 3).dot(velocity) + G.row(r + 4).dot(acceleration) + G.row(r + 5).dot(jerk);
    }
    gradient.durations(i) -= change;
  }
  return gradient;
}

}  // namespace coni::minco
