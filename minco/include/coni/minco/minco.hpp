#pragma once
// MINCO with s = 3: the minimum-jerk piecewise quintic through given waypoints with given
// piece durations (Wang et al., "Geometrically Constrained Trajectory Optimization for
// Multicopters"). Its coefficients solve one banded linear system, in O(pieces); the
// gradients of any cost through those coefficients come from the adjoint of the same system.
#include <vector>

#include <Eigen/Core>

#include "coni/minco/banded.hpp"

namespace coni::minco {

// Position, velocity, acceleration at one end, in N (m, m/s, m/s^2).
struct BoundaryState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

// A piecewise quintic. Piece i's coefficients are rows 6i..6i+5 of coefficients() in
// ascending powers of the time since the piece's start.
class Trajectory {
 public:
  Trajectory() = default;
  Trajectory(std::vector<double> durations, Eigen::MatrixX3d coefficients);
  int pieces() const { return static_cast<int>(durations_.size()); }
  double duration() const { return starts_.empty() ? 0.0 : starts_.back() + durations_.back(); }
  const std::vector<double>& durations() const { return durations_; }
  double pieceStart(int piece) const { return starts_[piece]; }
  Eigen::Matrix<double, 6, 3> pieceCoefficients(int piece) const { return coefficients_.middleRows<6>(6 * piece); }
  const Eigen::MatrixX3d& coefficients() const { return coefficients_; }
  // The `order`-th derivative (0 position ... 5) at time t_s, clamped to [0, duration].
  Eigen::Vector3d evaluate(double t_s, int order) const;
  int pieceAt(double t_s) const;

 private:
  std::vector<double> durations_, starts_;
  Eigen::MatrixX3d coefficients_;
};

// The `order`-th derivative of a quintic piece at time tau since its start.
Eigen::Vector3d evaluatePiece(const Eigen::Matrix<double, 6, 3>& coefficients, double tau, int order);

class MinimumJerk {
 public:
  // waypoints: 3 x (pieces - 1) intermediate positions; durations: one per piece, > 0.
  void solve(const BoundaryState& head, const BoundaryState& tail, const Eigen::Matrix3Xd& waypoints,
             const Eigen::VectorXd& durations);
  int pieces() const { return pieces_; }
  const Eigen::MatrixX3d& coefficients() const { return coefficients_; }
  Trajectory trajectory() const;

  // Integral of the squared jerk over the whole trajectory (m^2/s^5).
  double energy() const;
  // Adds the energy's partial derivatives: in the coefficients and, explicitly, in the durations.
  void addEnergyPartials(Eigen::MatrixX3d& dF_dc, Eigen::VectorXd& dF_dT) const;

  // Total derivatives of a cost F(c(q, T, head, tail), T) from its partials.
  struct Gradient {
    Eigen::Matrix3Xd waypoints;
    Eigen::VectorXd durations;
    Eigen::Matrix3d head;  // columns: d/d position, velocity, acceleration
    Eigen::Matrix3d tail;
  };
  Gradient propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT) const;

 private:
  int pieces_ = 0;
  Eigen::VectorXd durations_;
  BandedMatrix system_;  // LU-factored
  Eigen::MatrixX3d coefficients_;
};

}  // namespace coni::minco
