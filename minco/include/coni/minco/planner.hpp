#pragma once
// Limit-respecting time allocation for MINCO: minimise jerk energy + rho * total time over
// the durations (and, where freed, the waypoints), under the speed, acceleration, thrust and
// tilt-rate limits sampled on every piece. Solved in the reduced space as GCOPTER does: a
// smooth positive map of free variables to durations, L-BFGS on an augmented Lagrangian of
// the sampled limits, every gradient through MINCO's adjoint (thrust and tilt rate through
// the flatness map's gradients). O(pieces) per iteration. Afterwards the true extrema are
// found on every piece from polynomial roots (extrema.hpp) and, in optimise mode, all
// durations are stretched until none is broken: a trajectory that leaves planTrajectory()
// never breaks a limit anywhere in continuous time, or planTrajectory() throws saying which.
#include <functional>
#include <string>
#include <vector>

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
  double thrust_min_mps2 = 0.0;      // |a - g| >= this
  double thrust_max_mps2 = 0.0;      // |a - g| <= this
  double max_tilt_rate_radps = 0.0;  // |z_B'| = sqrt(wx^2 + wy^2) <= this (so each of |wx|, |wy|)
};

enum class TimeMode {
  kOptimise,  // durations free, rho weighs the total time
  kFixed,     // durations as given
  kTotal,     // durations free, their sum fixed
};

// What the optimiser is doing, for a progress display (libraries never print).
struct PlanProgress {
  const char* stage = "";  // "optimising", "stretching", "shortest feasible time"
  int iterations = 0;
  double elapsed_s = 0.0;
  double max_violation = 0.0;  // of the sampled limits, relative
};

// Work the planner refuses up front (InputError naming the limit).
inline constexpr int kMaxPieces = 501;
inline constexpr double kMaxDuration_s = 3600.0;
// The ranges of the problem's own settings, which the trajectory spec declares (one owner):
// free_radius_m in (0, kMaxFreeRadius_m], samples_per_piece in [kMinSamplesPerPiece, kMaxSamplesPerPiece].
inline constexpr double kMaxFreeRadius_m = 100.0;
inline constexpr int kMinSamplesPerPiece = 2, kMaxSamplesPerPiece = 64;
// The planner's errors name the problem's fields by the trajectory spec's keys (limits.max_speed_mps,
// time.durations_s, ...; docs/trajectory-spec.md): the spec is its one source, and
// tests/test_planner.cpp checks that each key named exists in the spec's declarations.

struct PlanProblem {
  BoundaryState head, tail;
  Eigen::Matrix3Xd waypoints;        // 3 x (pieces - 1)
  bool free_waypoints = false;       // the optimiser may move each waypoint within free_radius_m of it
  double free_radius_m = 1.0;
  bool periodic = false;             // a lap from head.position back to it, C4 at the seam; tail unused
  TimeMode time_mode = TimeMode::kOptimise;
  Eigen::VectorXd durations;         // kFixed: the durations (s)
  double total_duration_s = 0.0;     // kTotal
  double rho = 10.0;                 // weight of the total time against jerk energy
  Limits limits;
  int samples_per_piece = 8;         // limit samples on each piece (plus its ends)
  int max_iterations = 3000;         // L-BFGS iterations over all outer rounds
  std::function<void(const PlanProgress&)> progress;  // called every few iterations, if set
};

enum class PlanStatus {
  kConverged,       // stationary to tolerance, sampled limits met to tolerance
  kNotConverged,    // stopped early (iteration cap or no descent); the iterate was kept, then made feasible
  kNothingToSolve,  // fixed durations and nothing free
};
const char* planStatusName(PlanStatus status);

// A limit at (or within 0.1 % of) its value on the final trajectory.
struct BindingLimit {
  std::string field;  // e.g. "max_speed_mps"
  double value = 0.0, limit = 0.0, time_s = 0.0;
};

struct PlanInfo {
  PlanStatus status = PlanStatus::kNothingToSolve;
  std::string solver_message;  // why it stopped
  int iterations = 0;          // L-BFGS iterations
  int outer_iterations = 0;    // augmented-Lagrangian rounds
  int evaluations = 0;         // objective and gradient evaluations
  int stretch_rounds = 0;      // rounds of stretching after the optimiser
  double stretch_factor = 1.0;  // all durations were multiplied by this
  double solve_time_s = 0.0;
  double energy = 0.0;         // jerk energy of the final trajectory
  TrajectoryExtrema extrema;   // true extrema of the final trajectory
  std::vector<BindingLimit> binding;
};

struct PlanResult {
  Trajectory trajectory;
  Eigen::Matrix3Xd waypoints;  // as used (moved, when free)
  BoundaryState head, tail;    // as used (a lap's seam state, when periodic)
  PlanInfo info;
};

// Throws InputError naming the field and value when the problem is malformed or over a
// budget, or when its limits cannot be met: a boundary state above a limit, or fixed or total
// time too short (the message says which limit binds where, and the shortest feasible time).
PlanResult planTrajectory(const PlanProblem& problem);

// The first limit broken by `extrema`, as "limits.max_speed_mps: 1.62 at t = 2.31 s exceeds 1.5";
// empty when none is (a relative slack of 1e-9 absorbs round-off).
std::string firstViolation(const TrajectoryExtrema& extrema, const Limits& limits);

// `plan` with every duration multiplied by at least `factor` (a lap scales exactly), then
// stretched further until the exact check passes again; for a check the planner does not
// make (the yaw rate of the sampled reference). Throws InputError as planTrajectory().
PlanResult stretchPlan(const PlanProblem& problem, const PlanResult& plan, double factor);

}  // namespace coni::minco
