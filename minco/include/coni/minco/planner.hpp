#pragma once
// Limit-respecting time allocation for MINCO: minimise jerk energy + rho * total time over
// the durations (and, where freed, the waypoints and a periodic trajectory's seam velocity
// and acceleration), with the speed and acceleration limits as constraints at samples of
// every piece, solved by Ipopt with MINCO's analytic gradients. Afterwards the true maxima
// are found on every piece (extrema.hpp) and offending pieces are stretched until no limit
// is broken: a trajectory that leaves planTrajectory() never breaks one.
#include <string>

#include <Eigen/Core>

#include "coni/minco/extrema.hpp"
#include "coni/minco/minco.hpp"

namespace coni::minco {

// Limits in N; 0 means none.
struct Limits {
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double max_horizontal_speed_mps = 0.0;
  double max_vertical_speed_mps = 0.0;
  double max_horizontal_accel_mps2 = 0.0;
  double max_vertical_accel_mps2 = 0.0;
};

enum class TimeMode {
  kOptimise,  // durations free, rho weighs the total time
  kFixed,     // durations as given
  kTotal,     // durations free, their sum fixed
};

struct PlanProblem {
  BoundaryState head, tail;
  Eigen::Matrix3Xd waypoints;        // 3 x (pieces - 1)
  bool free_waypoints = false;       // the optimiser may move the waypoints
  bool periodic = false;             // tail = head position; seam velocity and acceleration free and shared
  TimeMode time_mode = TimeMode::kOptimise;
  Eigen::VectorXd durations;         // kFixed: the durations (s)
  double total_duration_s = 0.0;     // kTotal
  double rho = 10.0;                 // weight of the total time against jerk energy
  Limits limits;
  int samples_per_piece = 8;         // constraint samples on each piece (plus its ends)
  int max_iterations = 500;
};

enum class PlanStatus {
  kSolved,          // Ipopt converged
  kAcceptable,      // Ipopt stopped at an acceptable point
  kSolverStopped,   // Ipopt stopped early; its last iterate was kept, then made feasible
  kNothingToSolve,  // fixed durations and nothing free
};
const char* planStatusName(PlanStatus status);

struct PlanInfo {
  PlanStatus status = PlanStatus::kNothingToSolve;
  std::string solver_message;  // Ipopt's return status
  int iterations = 0;
  int stretch_rounds = 0;      // rounds of stretching after the optimiser
  double solve_time_s = 0.0;
  double energy = 0.0;         // jerk energy of the final trajectory
  TrajectoryExtrema extrema;   // true maxima of the final trajectory
};

struct PlanResult {
  Trajectory trajectory;
  Eigen::Matrix3Xd waypoints;  // as used (moved, when free)
  BoundaryState head, tail;    // as used (the seam's, when periodic)
  PlanInfo info;
};

// Throws InputError naming the field and value when the problem is malformed or its limits
// cannot be met (a boundary speed above the limit, a fixed time too short).
PlanResult planTrajectory(const PlanProblem& problem);

// The first limit broken by `extrema`, as "limits.max_speed_mps: 1.62 at t = 2.31 s exceeds 1.5";
// empty when none is (a relative slack of 1e-9 absorbs round-off).
std::string firstViolation(const TrajectoryExtrema& extrema, const Limits& limits);

}  // namespace coni::minco
