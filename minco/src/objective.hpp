#pragma once
// Private to minco/: the planner's objective in its free variables (planner.hpp): jerk energy
// [+ rho * total time] + the augmented-Lagrangian (PHR) terms of the limits sampled on every
// piece and of the free waypoints' balls, with its gradient through MINCO's adjoint.
//
// Variables: one a piece for the durations (kOptimise: T = kMinimumPieceDuration_s + map(tau);
// kTotal: T proportional to map(tau), summing to total_s; none for kFixed), then, when the
// waypoints are free, three a waypoint, its offset in units of free_radius_m.
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coni/minco/minco.hpp"
#include "coni/minco/planner.hpp"

namespace coni::minco {

// The MINCO trajectory `problem` asks for through `waypoints` in `durations` (a lap or two ends).
void solveMinco(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, const Eigen::VectorXd& durations);

class PlanObjective {
 public:
  explicit PlanObjective(const PlanProblem& problem);  // keeps a reference to `problem`

  int size() const { return timeVariables() + (problem_.free_waypoints ? 3 * (pieces_ - 1) : 0); }
  double penalty() const { return penalty_; }
  void setPenalty(double rho) { penalty_ = rho; }
  int evaluations() const { return evaluations_; }
  int extraSamples() const { return static_cast<int>(extra_.size()); }
  // More samples (piece, fraction of its duration), where the exact check found a limit broken
  // between the regular ones; their multipliers start at 0.
  void addSample(int piece, double fraction);

  Eigen::VectorXd initialPoint(const Eigen::VectorXd& durations) const;
  // The durations and waypoints a point stands for.
  void unpack(const Eigen::VectorXd& z, Eigen::VectorXd& durations, Eigen::Matrix3Xd& waypoints) const;

  // The objective and its gradient; INFINITY outside the domain (a duration not finite or
  // absurdly long) or where anything is not finite.
  double evaluate(const Eigen::VectorXd& z, Eigen::VectorXd& gradient);

  // The largest violation of the sampled limits (and the free waypoints' balls) and of
  // complementarity, relative, at the last point evaluated.
  double violation() const;
  void updateMultipliers();
  bool constrainedAtAll() const { return !kinds_.empty() || problem_.free_waypoints; }
  double maxSampledViolation() const;  // of the limits alone, for the progress display

 private:
  int timeVariables() const { return problem_.time_mode == TimeMode::kFixed ? 0 : pieces_; }
  double waypointTerms(const Eigen::VectorXd& z, Eigen::VectorXd& gradient);
  double sampledTerms();
  double sampleTerms(int i, const Eigen::Matrix<double, 6, 3>& c, double fraction, std::size_t& index);

  const PlanProblem& problem_;
  int pieces_, samples_;
  std::vector<int> kinds_;  // the limit kinds set (limit_kinds.hpp)
  std::vector<std::pair<int, double>> extra_;
  std::vector<double> inverse_squared_, multipliers_, values_, ball_multipliers_, ball_values_;
  double penalty_ = 1.0;
  bool any_active_ = false;
  int evaluations_ = 0;
  MinimumJerk minco_;
  MinimumJerk::Gradient energy_gradient_, penalty_gradient_;
  Eigen::MatrixX3d dF_dc_;
  Eigen::VectorXd dF_dT_, durations_;
  Eigen::Matrix3Xd waypoints_;
};

}  // namespace coni::minco
