#pragma once
// MINCO with s = 3: the minimum-jerk piecewise quintic through given waypoints with given
// piece durations (Wang et al., "Geometrically Constrained Trajectory Optimization for
// Multicopters"). Solved in its joint states: each piece is the quintic Hermite of the
// position, velocity and acceleration at its two ends, and the unknown velocities and
// accelerations at the joints make the jerk energy stationary (which is continuity of jerk
// and snap there). That system is symmetric positive definite and block tridiagonal with
// 2x2 blocks shared by the three axes: O(pieces), stable without pivoting, no allocation
// once sized. A closed lap (solvePeriodic) treats its seam as one more joint. Gradients of
// any cost through the coefficients come from the adjoint of the same system.
#include <vector>

#include <Eigen/Core>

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
  // Open: from head to tail. waypoints: 3 x (pieces - 1) intermediate positions;
  // durations: one per piece, > 0.
  void solve(const BoundaryState& head, const BoundaryState& tail, const Eigen::Matrix3Xd& waypoints,
             const Eigen::VectorXd& durations);
  // Closed: a lap from seam_position through the waypoints (at least one) back to it,
  // continuous through snap at the seam as at every joint.
  void solvePeriodic(const Eigen::Vector3d& seam_position, const Eigen::Matrix3Xd& waypoints,
                     const Eigen::VectorXd& durations);
  bool periodic() const { return periodic_; }
  int pieces() const { return pieces_; }
  const Eigen::MatrixX3d& coefficients() const { return coefficients_; }
  const Eigen::VectorXd& durations() const { return durations_; }
  Trajectory trajectory() const;
  // The state at joint k (0: the start, pieces(): the end; the seam of a lap is both).
  BoundaryState joint(int k) const;

  // Integral of the squared jerk over the whole trajectory (m^2/s^5).
  double energy() const;
  // Adds the energy's partial derivatives: in the coefficients and, explicitly, in the durations.
  void addEnergyPartials(Eigen::MatrixX3d& dF_dc, Eigen::VectorXd& dF_dT) const;

  // Total derivatives of a cost F(c(q, T, head, tail), T) from its partials. For a lap,
  // head.col(0) is the derivative in the seam position, and the rest of head and tail is 0.
  struct Gradient {
    Eigen::Matrix3Xd waypoints;
    Eigen::VectorXd durations;
    Eigen::Matrix3d head = Eigen::Matrix3d::Zero();  // columns: d/d position, velocity, acceleration
    Eigen::Matrix3d tail = Eigen::Matrix3d::Zero();
  };
  // Allocates nothing when `gradient` already has its sizes.
  void propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT, Gradient& gradient) const;
  Gradient propagate(const Eigen::MatrixX3d& dF_dc, const Eigen::VectorXd& dF_dT) const;
  // The total gradient of energy() alone, without the adjoint solve: the joint states are
  // optimal for the energy, so only its explicit dependence remains (the envelope theorem).
  void energyGradient(Gradient& gradient) const;

 private:
  struct Block {  // a 2x2 matrix on (velocity, acceleration), row major
    double a = 0, b = 0, c = 0, d = 0;
  };
  void prepare(int pieces, bool periodic, const Eigen::VectorXd& durations);
  void factorize();
  // x <- K^-1 x for the unknown joints' (v, a) per axis; x holds 2 rows per joint (v, a).
  void solveJoints(double* x) const;
  void buildCoefficients();

  int pieces_ = 0;
  bool periodic_ = false;
  Eigen::VectorXd durations_;
  Eigen::Matrix3Xd p_, v_, a_;  // joint states, 3 x (pieces + 1)
  Eigen::MatrixX3d coefficients_;
  // Factorisation of the joint system over the chain of joints 1..pieces-1, and for a lap
  // the seam (joint 0) bordered onto it.
  std::vector<Block> inverse_pivot_, multiplier_, upper_;
  std::vector<Block> border_;  // lap: K_chain^-1 C, per chain joint
  Block seam_inverse_;
  mutable std::vector<double> work_;  // 6 per joint: the right-hand sides of the solves
};

}  // namespace coni::minco
