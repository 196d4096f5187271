#pragma once
// The trajectory spec (YAML, docs/trajectory-spec.md) and the author pipeline:
// spec -> MINCO under every controller limit -> continuous yaw -> flatness -> reference
// samples, checked as `coni check` checks them before they are returned.
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/vehicles/vehicle.hpp"

#include "coni/common/config.hpp"
#include "coni/common/reference.hpp"
#include "coni/minco/planner.hpp"
#include "coni/trajectories/check.hpp"

namespace coni::trajectories {

struct StateSpec {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m, in N
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2
  void visit(ConfigVisitor& v);
};

struct TimeSpec {
  std::string mode = "optimise";    // optimise, fixed or total
  std::vector<double> durations_s;  // fixed: one per piece (waypoints + 1)
  double total_s = 0.0;             // total: the sum of the durations
  double rho = 10.0;                // optimise: weight of total time against jerk energy
  void visit(ConfigVisitor& v);
};

// Kinematic limits are off (0) unless set; the thrust range and body rates default to the
// paper vehicle's limits (the controller's bounds on it), so that an authored file passes
// `coni check`.
struct LimitSpec {
  double max_speed_mps = 0.0;  // 0: none
  double max_accel_mps2 = 0.0;
  double max_horizontal_speed_mps = 0.0;
  double max_vertical_speed_mps = 0.0;
  double max_horizontal_accel_mps2 = 0.0;
  double max_vertical_accel_mps2 = 0.0;
  double thrust_min_mps2 = vehicles::VehicleLimits{}.thrust_min_mps2;
  double thrust_max_mps2 = vehicles::VehicleLimits{}.thrust_max_mps2;
  double max_rate_xy_radps = vehicles::VehicleLimits{}.rate_max_xy_radps;
  double max_rate_z_radps = vehicles::VehicleLimits{}.rate_max_z_radps;
  void visit(ConfigVisitor& v);
  minco::Limits toLimits() const;
  CheckLimits toCheckLimits() const;
};

struct YawConfig {
  std::string mode = "constant";  // constant, velocity or face-point
  double value_rad = 0.0;         // constant; elsewhere the yaw where no heading is defined
  Eigen::Vector3d point_N_m = Eigen::Vector3d::Zero();  // face-point
  void visit(ConfigVisitor& v);
};

// Budgets and ranges, refused up front (docs/trajectory-spec.md).
inline constexpr int kMaxWaypoints = minco::kMaxPieces - 1;
inline constexpr double kMaxCoordinate_m = 1000.0;
inline constexpr double kMaxBoundarySpeed_mps = 50.0;
inline constexpr double kMaxBoundaryAccel_mps2 = 50.0;
inline constexpr long kMaxSamples = 360000;

struct TrajectorySpec {
  std::string name;
  StateSpec start, goal;                   // goal is ignored when periodic (a lap ends at its start)
  std::vector<Eigen::Vector3d> waypoints;  // intermediate positions, in N
  bool free_waypoints = false;             // let the optimiser move them, each within free_waypoints_radius_m
  double free_waypoints_radius_m = 1.0;
  bool periodic = false;                   // a lap, as smooth at its seam as at any joint
  TimeSpec time;
  LimitSpec limits;
  YawConfig yaw;
  double sample_step_s = 0.01;
  int samples_per_piece = 8;               // limit samples per piece in the optimiser
  int max_iterations = 3000;               // the optimiser's iteration budget
  void visit(ConfigVisitor& v);
  void validate() const;
};

// Reads and validates a spec file with --set overrides; errors name the file.
TrajectorySpec loadSpec(const std::string& path, const std::vector<ConfigOverride>& overrides);

struct AuthorProgress {
  std::string stage;  // "optimising", "stretching", "sampling", ...
  int iterations = 0;
  double elapsed_s = 0.0;
};

struct AuthorOptions {
  std::function<void(const AuthorProgress&)> progress;  // libraries never print: the caller renders
};

struct AuthorResult {
  Reference reference;
  minco::PlanResult plan;
  CheckReport check;                  // the written samples against the spec's limits: always feasible
  int yaw_blends = 0;                 // stretches where the yaw was blended (not the mode's heading)
  std::vector<std::string> warnings;  // e.g. a trajectory far longer than its limits need
};

// Plans and samples the spec. `origin` is recorded in the reference header. Throws
// InputError for limits that cannot be met (naming the limit, where it binds and, for fixed
// or total time, the shortest feasible duration), an attitude that is undefined, or work
// over a budget. An unconverged optimiser is not an error here: see plan.info.status.
AuthorResult author(const TrajectorySpec& spec, const std::string& origin, const AuthorOptions& options = {});

}  // namespace coni::trajectories
