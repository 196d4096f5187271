#include "coni/trajectories/spec.hpp"

#include <chrono>
#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/common/text.hpp"
#include "coni/flatness/flatness.hpp"
#include "coni/trajectories/yaw_profile.hpp"

namespace coni::trajectories {

void StateSpec::visit(ConfigVisitor& v) {
  v.field("position", position, "m, in N", Range::within(kMaxCoordinate_m));
  v.field("velocity", velocity, "m/s, in N", Range::within(kMaxBoundarySpeed_mps));
  v.field("acceleration", acceleration, "m/s^2, in N", Range::within(kMaxBoundaryAccel_mps2));
}

void TimeSpec::visit(ConfigVisitor& v) {
  v.field("mode", mode, "optimise (rho trades time for smoothness), fixed (durations_s) or total (total_s)");
  v.field("durations_s", durations_s, "fixed: one duration per piece (waypoints + 1)",
          Range::closed(0.02, minco::kMaxDuration_s));
  v.field("total_s", total_s, "total: the sum of the durations");
  v.field("rho", rho, "optimise: weight of the total time against the jerk energy", Range::openLow(0.0, 1e6));
}

void LimitSpec::visit(ConfigVisitor& v) {
  // A kinematic or rate limit is off at 0; the thrust range must let the vehicle hover.
  const Range limit = Range::closed(0.01, 100.0).orZero();
  v.field("max_speed_mps", max_speed_mps, "norm of the velocity in N (0: none)", limit);
  v.field("max_accel_mps2", max_accel_mps2, "norm of the acceleration in N (0: none)", limit);
  v.field("max_horizontal_speed_mps", max_horizontal_speed_mps, "(0: none)", limit);
  v.field("max_vertical_speed_mps", max_vertical_speed_mps, "(0: none)", limit);
  v.field("max_horizontal_accel_mps2", max_horizontal_accel_mps2, "(0: none)", limit);
  v.field("max_vertical_accel_mps2", max_vertical_accel_mps2, "(0: none)", limit);
  v.field("thrust_min_mps2", thrust_min_mps2,
          "lowest mass-normalised thrust |a - g| (the controller's: 2; 0: none; at or above gravity it cannot hover)",
          Range::openHigh(0.0, kGravity_mps2));
  v.field("thrust_max_mps2", thrust_max_mps2, "highest thrust (the paper vehicle's: 19.9; 0: none)",
          Range::openLow(kGravity_mps2, 100.0).orZero());
  v.field("max_rate_xy_radps", max_rate_xy_radps, "roll and pitch rate, kept as sqrt(wx^2 + wy^2) (the controller's: 3.14)",
          limit);
  v.field("max_rate_z_radps", max_rate_z_radps, "yaw rate |wz| (the controller's: 3.14)", limit);
}

minco::Limits LimitSpec::toLimits() const {
  minco::Limits l;
  l.max_speed_mps = max_speed_mps;
  l.max_accel_mps2 = max_accel_mps2;
  l.max_horizontal_speed_mps = max_horizontal_speed_mps;
  l.max_vertical_speed_mps = max_vertical_speed_mps;
  l.max_horizontal_accel_mps2 = max_horizontal_accel_mps2;
  l.max_vertical_accel_mps2 = max_vertical_accel_mps2;
  l.thrust_min_mps2 = thrust_min_mps2;
  l.thrust_max_mps2 = thrust_max_mps2;
  l.max_tilt_rate_radps = max_rate_xy_radps;
  return l;
}

CheckLimits LimitSpec::toCheckLimits() const {
  CheckLimits l;
  l.max_speed_mps = max_speed_mps;
  l.max_accel_mps2 = max_accel_mps2;
  l.thrust_min_mps2 = thrust_min_mps2;
  l.thrust_max_mps2 = thrust_max_mps2 > 0.0 ? thrust_max_mps2 : 1000.0;
  l.max_rate_xy_radps = max_rate_xy_radps > 0.0 ? max_rate_xy_radps : 1000.0;
  l.max_rate_z_radps = max_rate_z_radps > 0.0 ? max_rate_z_radps : 1000.0;
  return l;
}

void YawConfig::visit(ConfigVisitor& v) {
  v.field("mode", mode, "constant, velocity (along the horizontal velocity) or face-point");
  v.field("value_rad", value_rad, "constant: the yaw; other modes: the yaw where no heading is ever defined",
          Range::within(100.0));
  v.field("point_N_m", point_N_m, "face-point: the point x_B turns to (the target's origin by default)",
          Range::within(kMaxCoordinate_m));
}

void TrajectorySpec::visit(ConfigVisitor& v) {
  v.field("name", name, "recorded in the reference file (one line, at most 100 characters)");
  v.section("start", start, "state at t = 0");
  v.section("goal", goal, "state at the end (ignored when periodic)");
  v.field("waypoints", waypoints, "intermediate positions [[x, y, z], ...], in N", Range::within(kMaxCoordinate_m));
  v.field("free_waypoints", free_waypoints, "let the optimiser move the waypoints");
  v.field("free_waypoints_radius_m", free_waypoints_radius_m, "free_waypoints: how far each may move from where it is given",
          Range::openLow(0.0, minco::kMaxFreeRadius_m));
  v.field("periodic", periodic, "a lap that closes on itself, continuous through snap at its seam");
  v.section("time", time, "time allocation");
  v.section("limits", limits, "the authored trajectory never breaks them");
  v.section("yaw", yaw, "yaw of the quadrotor along the trajectory");
  v.field("sample_step_s", sample_step_s, "step of the reference file", Range::closed(0.001, 1.0));
  v.field("samples_per_piece", samples_per_piece, "limit samples per piece in the optimiser", Range::closed(minco::kMinSamplesPerPiece, minco::kMaxSamplesPerPiece));
  v.field("max_iterations", max_iterations, "the optimiser's iteration budget; beyond it authoring fails as unconverged",
          Range::closed(1, 100000));
}

// The rules between fields; each field's own range is declared in visit() and checked first.
void TrajectorySpec::validate() const {
  if (name.empty()) throw InputError("name: must be given");
  if (name.size() > 100) throw InputError("name: " + std::to_string(name.size()) + " characters, at most 100");
  for (char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      throw InputError("name: contains a control character (a line break?): the reference header holds one line");
  if (name.front() == ' ' || name.back() == ' ') throw InputError("name: '" + name + "' starts or ends with a space");
  if (time.mode != "optimise" && time.mode != "fixed" && time.mode != "total")
    throw InputError("time.mode: unknown mode '" + time.mode + "' (known: optimise, fixed, total)");
  if (static_cast<long>(waypoints.size()) > kMaxWaypoints)
    throw InputError("waypoints: " + std::to_string(waypoints.size()) + " waypoints exceed the budget of " +
                     std::to_string(kMaxWaypoints));
  const std::size_t pieces = waypoints.size() + 1;
  if (time.mode == "fixed") {
    if (time.durations_s.size() != pieces)
      throw InputError("time.durations_s: " + std::to_string(time.durations_s.size()) + " durations for " +
                       std::to_string(waypoints.size()) + " waypoints: expected " + std::to_string(pieces) + " (waypoints + 1)");
    double sum = 0.0;  // each duration's range is declared with the field
    for (const double d : time.durations_s) sum += d;
    requireField(sum <= minco::kMaxDuration_s, "time.durations_s", "of a sum within the budget of 3600 s", sum);
  } else if (!time.durations_s.empty()) {
    throw InputError("time.durations_s: given, but time.mode is '" + time.mode + "' (durations_s needs mode fixed)");
  }
  // total_s is read only in mode total, so its range is a rule with the mode, not the field's.
  if (time.mode == "total") requireField(time.total_s > 0.0 && time.total_s <= minco::kMaxDuration_s, "time.total_s", "in (0, 3600]", time.total_s);
  if (yaw.mode != "constant" && yaw.mode != "velocity" && yaw.mode != "face-point")
    throw InputError("yaw.mode: unknown mode '" + yaw.mode + "' (known: constant, velocity, face-point)");
  if (periodic && waypoints.empty()) throw InputError("waypoints: a periodic trajectory needs at least one waypoint");
  const bool at_rest = start.velocity.isZero() && start.acceleration.isZero() && goal.velocity.isZero() &&
                       goal.acceleration.isZero();
  if (!periodic && waypoints.empty() && time.mode == "optimise" && at_rest && start.position == goal.position)
    throw InputError("goal.position: equals start.position with nothing between: the optimal trajectory has zero time "
                     "(add waypoints, or use time.mode fixed)");
  // A path no speed limit lets finish within the budget: refused before any work.
  if (limits.max_speed_mps > 0.0) {
    double length = 0.0;
    Eigen::Vector3d previous = start.position;
    for (const Eigen::Vector3d& w : waypoints) length += (w - previous).norm(), previous = w;
    length += ((periodic ? start.position : goal.position) - previous).norm();
    if (length / limits.max_speed_mps > minco::kMaxDuration_s)
      throw InputError("limits.max_speed_mps: " + formatNumber(limits.max_speed_mps) + " m/s over the " +
                       formatNumber(std::round(length)) + " m path needs more than the budget of 3600 s");
  }
}

TrajectorySpec loadSpec(const std::string& path, const std::vector<ConfigOverride>& overrides) {
  TrajectorySpec spec;
  loadConfig(path, overrides, spec);
  return spec;
}

AuthorResult author(const TrajectorySpec& spec, const std::string& origin, const AuthorOptions& options) {
  validateConfig(spec);
  const auto started = std::chrono::steady_clock::now();
  auto report = [&](const std::string& stage, int iterations) {
    if (options.progress)
      options.progress({stage, iterations, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()});
  };
  minco::PlanProblem problem;
  problem.head = {spec.start.position, spec.start.velocity, spec.start.acceleration};
  problem.tail = spec.periodic ? problem.head : minco::BoundaryState{spec.goal.position, spec.goal.velocity, spec.goal.acceleration};
  problem.waypoints.resize(3, static_cast<Eigen::Index>(spec.waypoints.size()));
  for (std::size_t i = 0; i < spec.waypoints.size(); ++i) problem.waypoints.col(static_cast<Eigen::Index>(i)) = spec.waypoints[i];
  problem.free_waypoints = spec.free_waypoints;
  problem.free_radius_m = spec.free_waypoints_radius_m;
  problem.periodic = spec.periodic;
  problem.time_mode = spec.time.mode == "fixed" ? minco::TimeMode::kFixed
                      : spec.time.mode == "total" ? minco::TimeMode::kTotal : minco::TimeMode::kOptimise;
  problem.durations = Eigen::Map<const Eigen::VectorXd>(spec.time.durations_s.data(), static_cast<Eigen::Index>(spec.time.durations_s.size()));
  problem.total_duration_s = spec.time.total_s;
  problem.rho = spec.time.rho;
  problem.limits = spec.limits.toLimits();
  problem.samples_per_piece = spec.samples_per_piece;
  problem.max_iterations = spec.max_iterations;
  if (options.progress) problem.progress = [&](const minco::PlanProgress& p) { report(p.stage, p.iterations); };

  AuthorResult result;
  result.plan = minco::planTrajectory(problem);

  flatness::YawSpec yaw;
  yaw.mode = spec.yaw.mode == "velocity" ? flatness::YawMode::kVelocity
             : spec.yaw.mode == "face-point" ? flatness::YawMode::kFacePoint : flatness::YawMode::kConstant;
  yaw.constant_rad = spec.yaw.value_rad;
  yaw.point_N_m = spec.yaw.point_N_m;
  const CheckLimits check_limits = spec.limits.toCheckLimits();

  // Sample, yaw, flatness, check; in optimise mode a failure of what only the samples show
  // (the yaw rate) stretches the plan and goes round again.
  for (int round = 0;; ++round) {
    report("sampling", round);
    const minco::Trajectory& trajectory = result.plan.trajectory;
    const double duration = trajectory.duration();
    const double count = std::floor(duration / spec.sample_step_s) + 2;
    if (count > static_cast<double>(kMaxSamples))
      throw InputError("sample_step_s: " + formatNumber(spec.sample_step_s) + " s over " + formatFixed(duration, 1) + " s makes " +
                       formatNumber(std::floor(count)) + " samples, above the budget of " + std::to_string(kMaxSamples));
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

    std::vector<flatness::FlatOutput> flats(times.size());
    YawProfileInput yaw_input;
    yaw_input.times_s = times;
    yaw_input.periodic = spec.periodic;
    yaw_input.period_s = duration;
    yaw_input.initial_yaw_rad = spec.yaw.value_rad;
    for (std::size_t k = 0; k < times.size(); ++k) {
      flatness::FlatOutput& flat = flats[k];
      flat.position = trajectory.evaluate(times[k], 0);
      flat.velocity = trajectory.evaluate(times[k], 1);
      flat.acceleration = trajectory.evaluate(times[k], 2);
      flat.jerk = trajectory.evaluate(times[k], 3);
      yaw_input.demand.push_back(flatness::yawDemand(yaw, flat));
      const double allowance = spec.limits.max_rate_z_radps > 0.0
                                   ? flatness::yawRateAllowance(flat.acceleration, flat.jerk, spec.limits.max_rate_z_radps)
                                   : INFINITY;
      yaw_input.allowance_radps.push_back(std::max(allowance, 1e-3));
    }
    const YawProfile profile = planYawProfile(yaw_input);
    result.yaw_blends = profile.blends;

    Reference reference;
    reference.name = spec.name;
    reference.sample_step_s = spec.sample_step_s;
    reference.periodic = spec.periodic;
    reference.duration_s = duration;
    reference.spec = origin;
    reference.max_speed_mps = spec.limits.max_speed_mps;
    reference.max_accel_mps2 = spec.limits.max_accel_mps2;
    reference.samples.reserve(times.size());
    for (std::size_t k = 0; k < times.size(); ++k) {
      flatness::FlatOutput& flat = flats[k];
      flat.yaw_rad = profile.yaw_rad[k];
      flat.yaw_rate_radps = profile.rate_radps[k];
      const flatness::FlatState state = flatness::flatToState(flat, times[k]);
      ReferenceSample sample;
      sample.t_s = times[k];
      sample.p_N_m = flat.position;
      sample.v_N_mps = flat.velocity;
      sample.a_N_mps2 = flat.acceleration;
      sample.q_NB = state.q_NB;
      // Keep q continuous in sign, so that interpolating between rows is meaningful.
      if (!reference.samples.empty() && reference.samples.back().q_NB.coeffs().dot(sample.q_NB.coeffs()) < 0.0)
        sample.q_NB.coeffs() = -sample.q_NB.coeffs();
      sample.thrust_mps2 = state.thrust_mps2;
      sample.rate_B_radps = state.rate_B_radps;
      reference.samples.push_back(sample);
    }

    report("checking", round);
    result.check = checkReference(reference, check_limits);
    if (result.check.feasible()) {
      result.reference = std::move(reference);
      break;
    }
    if (const auto& bad = result.check.inconsistency)
      throw InputError("sample_step_s: " + formatNumber(spec.sample_step_s) + " s is too coarse for this trajectory: its " +
                       bad->what + " columns disagree at t = " + formatFixed(bad->time_s, 3) + " s (residual " +
                       formatNumber(bad->residual) + ", tolerance " + formatNumber(bad->tolerance) + ")");
    const Violation& v = result.check.violations.front();
    const std::string what = "limits." + std::string(v.limit.rfind("attitude_", 0) == 0 ? "max_" + v.limit.substr(9) : v.limit) +
                             ": " + formatNumber(v.value) + " at t = " + formatFixed(v.time_s, 3) + " s exceeds " + formatNumber(v.bound);
    if (problem.time_mode != minco::TimeMode::kOptimise)
      throw InputError(what + (problem.time_mode == minco::TimeMode::kFixed ? " with the fixed durations" : " within time.total_s") +
                       " (the yaw of the sampled reference)");
    if (round >= 15) throw InputError(what + ": stretching the durations did not meet the limit");
    report("stretching", round);
    result.plan = minco::stretchPlan(problem, result.plan, std::clamp(v.value / v.bound, 1.02, 2.0));
  }

  // Honest about what the limits did: far longer than the path needs at them, or very slow.
  const double duration = result.plan.trajectory.duration();
  double length = 0.0;
  for (std::size_t k = 1; k < result.reference.samples.size(); ++k)
    length += (result.reference.samples[k].p_N_m - result.reference.samples[k - 1].p_N_m).norm();
  const double v = spec.limits.max_speed_mps, a = spec.limits.max_accel_mps2;
  const double line_time = std::max(v > 0.0 ? length / v : 0.0, a > 0.0 ? 2.0 * std::sqrt(length / a) : 0.0);
  if (line_time > 0.0 && duration > 3.0 * line_time)
    result.warnings.push_back("the trajectory lasts " + formatFixed(duration, 1) + " s, " + formatFixed(duration / line_time, 1) +
                              " times the " + formatFixed(line_time, 1) +
                              " s its path needs at the speed and acceleration limits (" +
                              (spec.time.mode == "optimise" ? "time.rho too small?"
                               : spec.time.mode == "total"  ? "time.total_s longer than needed?"
                                                            : "time.durations_s longer than needed?") +
                              ")");
  if (duration > 60.0 && length / duration < 0.1)
    result.warnings.push_back("the trajectory lasts " + formatFixed(duration, 1) + " s at a mean speed of " +
                              formatFixed(length / duration, 4) + " m/s (limits.max_speed_mps " + formatNumber(v) +
                              ", limits.max_accel_mps2 " + formatNumber(a) + ")");
  const LimitSpec paper;  // the paper vehicle's limits, coni check's defaults
  if (spec.limits.thrust_min_mps2 < paper.thrust_min_mps2 || spec.limits.thrust_max_mps2 == 0.0 ||
      spec.limits.thrust_max_mps2 > paper.thrust_max_mps2 || spec.limits.max_rate_xy_radps == 0.0 ||
      spec.limits.max_rate_xy_radps > paper.max_rate_xy_radps || spec.limits.max_rate_z_radps == 0.0 ||
      spec.limits.max_rate_z_radps > paper.max_rate_z_radps)
    result.warnings.push_back("limits: thrust or rate limits looser than the paper vehicle's (T in [" +
                              formatNumber(paper.thrust_min_mps2) + ", " + formatNumber(paper.thrust_max_mps2) + "] m/s^2, " +
                              formatNumber(paper.max_rate_xy_radps) + " rad/s): coni check with its defaults may refuse the result");
  return result;
}

}  // namespace coni::trajectories
