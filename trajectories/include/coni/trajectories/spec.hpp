#pragma once
// The trajectory spec (YAML, docs/trajectory-spec.md) and the author pipeline:
// spec -> MINCO with limits -> flatness -> reference samples.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/reference.hpp"
#include "coni/minco/planner.hpp"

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

struct LimitSpec {
  double max_speed_mps = 0.0;  // 0: none
  double max_accel_mps2 = 0.0;
  double max_horizontal_speed_mps = 0.0;
  double max_vertical_speed_mps = 0.0;
  double max_horizontal_accel_mps2 = 0.0;
  double max_vertical_accel_mps2 = 0.0;
  void visit(ConfigVisitor& v);
  minco::Limits toLimits() const;
};

struct YawConfig {
  std::string mode = "constant";  // constant, velocity or face-point
  double value_rad = 0.0;         // constant
  Eigen::Vector3d point_N_m = Eigen::Vector3d::Zero();  // face-point
  void visit(ConfigVisitor& v);
};

struct TrajectorySpec {
  std::string name;
  StateSpec start, goal;                   // goal is ignored when periodic (a lap ends at its start)
  std::vector<Eigen::Vector3d> waypoints;  // intermediate positions, in N
  bool free_waypoints = false;             // let the optimiser move them
  bool periodic = false;                   // closes on itself in position, velocity, acceleration
  TimeSpec time;
  LimitSpec limits;
  YawConfig yaw;
  double sample_step_s = 0.01;
  double min_thrust_mps2 = 0.5;            // below it the attitude is undefined: an error
  int samples_per_piece = 8;               // limit samples per piece in the optimiser
  void visit(ConfigVisitor& v);
  void validate() const;
};

// Reads and validates a spec file with --set overrides; errors name the file.
TrajectorySpec loadSpec(const std::string& path, const std::vector<ConfigOverride>& overrides);

struct AuthorResult {
  Reference reference;
  minco::PlanResult plan;
};

// Plans and samples the spec. `origin` is recorded in the reference header. Throws
// InputError for limits that cannot be met or an attitude that is undefined.
AuthorResult author(const TrajectorySpec& spec, const std::string& origin);

}  // namespace coni::trajectories
