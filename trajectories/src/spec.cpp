#include "coni/trajectories/spec.hpp"

#include <cmath>

#include "coni/common/rotation.hpp"
#include "coni/flatness/flatness.hpp"

namespace coni::trajectories {

void StateSpec::visit(ConfigVisitor& v) {
  v.field("position", position, "m, in N");
  v.field("velocity", velocity, "m/s, in N");
  v.field("acceleration", acceleration, "m/s^2, in N");
}

void TimeSpec::visit(ConfigVisitor& v) {
  v.field("mode", mode, "optimise (rho trades time for smoothness), fixed (durations_s) or total (total_s)");
  v.field("durations_s", durations_s, "fixed: one duration per piece (waypoints + 1)");
  v.field("total_s", total_s, "total: the sum of the durations");
  v.field("rho", rho, "optimise: weight of the total time against the jerk energy");
}

void LimitSpec::visit(ConfigVisitor& v) {
  v.field("max_speed_mps", max_speed_mps, "norm of the velocity in N (0: none)");
  v.field("max_accel_mps2", max_accel_mps2, "norm of the acceleration in N (0: none)");
  v.field("max_horizontal_speed_mps", max_horizontal_speed_mps, "(0: none)");
  v.field("max_vertical_speed_mps", max_vertical_speed_mps, "(0: none)");
  v.field("max_horizontal_accel_mps2", max_horizontal_accel_mps2, "(0: none)");
  v.field("max_vertical_accel_mps2", max_vertical_accel_mps2, "(0: none)");
}

minco::Limits LimitSpec::toLimits() const {
  return {max_speed_mps, max_accel_mps2, max_horizontal_speed_mps, max_vertical_speed_mps,
          max_horizontal_accel_mps2, max_vertical_accel_mps2};
}

void YawConfig::visit(ConfigVisitor& v) {
  v.field("mode", mode, "constant, velocity (along the horizontal velocity) or face-point");
  v.field("value_rad", value_rad, "constant: the yaw");
  v.field("point_N_m", point_N_m, "face-point: the point x_B turns to (the target's origin by default)");
}

void TrajectorySpec::visit(ConfigVisitor& v) {
  v.field("name", name, "recorded in the reference file");
  v.section("start", start, "state at t = 0");
  v.section("goal", goal, "state at the end (ignored when periodic)");
  v.field("waypoints", waypoints, "intermediate positions [[x, y, z], ...], in N");
  v.field("free_waypoints", free_waypoints, "let the optimiser move the waypoints");
  v.field("periodic", periodic, "close on itself in position, velocity and acceleration (laps)");
  v.section("time", time, "time allocation");
  v.section("limits", limits, "kinematic limits; the authored trajectory never breaks them");
  v.section("yaw", yaw, "yaw of the quadrotor along the trajectory");
  v.field("sample_step_s", sample_step_s, "step of the reference file");
  v.field("min_thrust_mps2", min_thrust_mps2, "thrust below this is an error (attitude undefined)");
  v.field("samples_per_piece", samples_per_piece, "limit samples per piece in the optimiser");
}

void TrajectorySpec::validate() const {
  if (name.empty()) throw InputError("name: must be given");
  if (time.mode != "optimise" && time.mode != "fixed" && time.mode != "total")
    throw InputError("time.mode: unknown mode '" + time.mode + "' (known: optimise, fixed, total)");
  const std::size_t pieces = waypoints.size() + 1;
  if (time.mode == "fixed") {
    if (time.durations_s.size() != pieces)
      throw InputError("time.durations_s: " + std::to_string(time.durations_s.size()) + " durations for " +
                       std::to_string(waypoints.size()) + " waypoints: expected " + std::to_string(pieces) + " (waypoints + 1)");
    for (std::size_t i = 0; i < pieces; ++i)
      requireField(time.durations_s[i] > 0.0, "time.durations_s[" + std::to_string(i) + "]", "> 0", time.durations_s[i]);
  } else if (!time.durations_s.empty()) {
    throw InputError("time.durations_s: given, but time.mode is '" + time.mode + "' (durations_s needs mode fixed)");
  }
  if (time.mode == "total") requireField(time.total_s > 0.0, "time.total_s", "> 0", time.total_s);
  if (time.mode == "optimise") requireField(time.rho > 0.0, "time.rho", "> 0", time.rho);
  const minco::Limits l = limits.toLimits();
  for (const auto& [field, value] : {std::pair{"limits.max_speed_mps", l.max_speed_mps}, {"limits.max_accel_mps2", l.max_accel_mps2},
                                     {"limits.max_horizontal_speed_mps", l.max_horizontal_speed_mps},
                                     {"limits.max_vertical_speed_mps", l.max_vertical_speed_mps},
                                     {"limits.max_horizontal_accel_mps2", l.max_horizontal_accel_mps2},
                                     {"limits.max_vertical_accel_mps2", l.max_vertical_accel_mps2}})
    requireField(value >= 0.0, field, ">= 0 (0: no limit)", value);
  if (yaw.mode != "constant" && yaw.mode != "velocity" && yaw.mode != "face-point")
    throw InputError("yaw.mode: unknown mode '" + yaw.mode + "' (known: constant, velocity, face-point)");
  requireField(sample_step_s > 0.0 && sample_step_s <= 1.0, "sample_step_s", "in (0, 1]", sample_step_s);
  requireField(min_thrust_mps2 > 0.0, "min_thrust_mps2", "> 0", min_thrust_mps2);
  requireField(samples_per_piece >= 2 && samples_per_piece <= 256, "samples_per_piece", "in [2, 256]", samples_per_piece);
  if (periodic && waypoints.empty()) throw InputError("waypoints: a periodic trajectory needs at least one waypoint");
  const bool at_rest = start.velocity.isZero() && start.acceleration.isZero() && goal.velocity.isZero() &&
                       goal.acceleration.isZero();
  if (!periodic && waypoints.empty() && time.mode == "optimise" && at_rest && start.position == goal.position)
    throw InputError("goal.position: equals start.position with nothing between: the optimal trajectory has zero time "
                     "(add waypoints, or use time.mode fixed)");
}

TrajectorySpec loadSpec(const std::string& path, const std::vector<ConfigOverride>& overrides) {
  TrajectorySpec spec;
  loadConfig(path, overrides, spec);
  return spec;
}

AuthorResult author(const TrajectorySpec& spec, const std::string& origin) {
  spec.validate();
  minco::PlanProblem problem;
  problem.head = {spec.start.position, spec.start.velocity, spec.start.acceleration};
  problem.tail = spec.periodic ? problem.head : minco::BoundaryState{spec.goal.position, spec.goal.velocity, spec.goal.acceleration};
  problem.waypoints.resize(3, static_cast<Eigen::Index>(spec.waypoints.size()));
  for (std::size_t i = 0; i < spec.waypoints.size(); ++i) problem.waypoints.col(static_cast<Eigen::Index>(i)) = spec.waypoints[i];
  problem.free_waypoints = spec.free_waypoints;
  problem.periodic = spec.periodic;
  problem.time_mode = spec.time.mode == "fixed" ? minco::TimeMode::kFixed
                      : spec.time.mode == "total" ? minco::TimeMode::kTotal : minco::TimeMode::kOptimise;
  problem.durations = Eigen::Map<const Eigen::VectorXd>(spec.time.durations_s.data(), static_cast<Eigen::Index>(spec.time.durations_s.size()));
  problem.total_duration_s = spec.time.total_s;
  problem.rho = spec.time.rho;
  problem.limits = spec.limits.toLimits();
  problem.samples_per_piece = spec.samples_per_piece;

  AuthorResult result;
  result.plan = minco::planTrajectory(problem);
  const minco::Trajectory& trajectory = result.plan.trajectory;
  const double duration = trajectory.duration();

  // Sample times: k * step; a non-periodic trajectory also gets its end, a periodic one stops
  // short of its period (the first sample stands for it).
  std::vector<double> times;
  for (long k = 0;; ++k) {
    // Rounded to the nanosecond, so that the file reads 1.89 and not 1.8900000000000001.
    const double t = std::round(k * spec.sample_step_s * 1e9) / 1e9;
    if (t > duration - 1e-9 * std::max(1.0, duration)) break;
    times.push_back(t);
  }
  if (!spec.periodic) times.push_back(duration);

  flatness::YawSpec yaw;
  yaw.mode = spec.yaw.mode == "velocity" ? flatness::YawMode::kVelocity
             : spec.yaw.mode == "face-point" ? flatness::YawMode::kFacePoint : flatness::YawMode::kConstant;
  yaw.constant_rad = spec.yaw.value_rad;
  yaw.point_N_m = spec.yaw.point_N_m;

  std::vector<flatness::FlatOutput> flats(times.size());
  std::vector<bool> defined(times.size());
  double yaw_rad = spec.yaw.value_rad;
  for (std::size_t k = 0; k < times.size(); ++k) {
    flatness::FlatOutput& flat = flats[k];
    flat.position = trajectory.evaluate(times[k], 0);
    flat.velocity = trajectory.evaluate(times[k], 1);
    flat.acceleration = trajectory.evaluate(times[k], 2);
    flat.jerk = trajectory.evaluate(times[k], 3);
    defined[k] = flatness::yawFor(yaw, flat, yaw_rad, flat.yaw_rad, flat.yaw_rate_radps);
    yaw_rad = flat.yaw_rad;
  }
  // Where the yaw is undefined before it first is (hovering above the point to face), take
  // that first yaw, so the reference does not turn on the spot at its start.
  for (std::size_t k = 0; k < times.size() && !defined[k]; ++k) {
    for (std::size_t j = k; j < times.size(); ++j)
      if (defined[j]) {
        flats[k].yaw_rad = flats[j].yaw_rad;
        break;
      }
  }

  Reference& reference = result.reference;
  reference.name = spec.name;
  reference.sample_step_s = spec.sample_step_s;
  reference.periodic = spec.periodic;
  reference.duration_s = duration;
  reference.spec = origin;
  reference.max_speed_mps = spec.limits.max_speed_mps;
  reference.max_accel_mps2 = spec.limits.max_accel_mps2;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const flatness::FlatState state = flatness::flatToState(flats[k], times[k], spec.min_thrust_mps2);
    ReferenceSample sample;
    sample.t_s = times[k];
    sample.p_N_m = flats[k].position;
    sample.v_N_mps = flats[k].velocity;
    sample.a_N_mps2 = flats[k].acceleration;
    sample.q_NB = state.q_NB;
    // Keep q continuous in sign, so that interpolating between rows is meaningful.
    if (!reference.samples.empty() && reference.samples.back().q_NB.coeffs().dot(sample.q_NB.coeffs()) < 0.0)
      sample.q_NB.coeffs() = -sample.q_NB.coeffs();
    sample.thrust_mps2 = state.thrust_mps2;
    sample.rate_B_radps = state.rate_B_radps;
    reference.samples.push_back(sample);
  }
  return result;
}

}  // namespace coni::trajectories
