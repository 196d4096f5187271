// The planner's procedure: validate the problem, optimise (augmented-Lagrangian rounds of
// L-BFGS on objective.hpp, refined where the exact check finds a limit broken between the
// samples), then stretch until the exact check passes. The limit kinds are limit_kinds.hpp's.
#include "coni/minco/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"
#include "lbfgs.hpp"
#include "limit_kinds.hpp"
#include "objective.hpp"

namespace coni::minco {
namespace {

using Clock = std::chrono::steady_clock;

// The optimiser: the sampled limits are met to this (relative); the stretch does the rest.
constexpr double kFeasibilityTolerance = 1e-5;
// Augmented-Lagrangian rounds: raising the penalty 10x a round from its start (at least 1) to
// its cap takes at most 14 rounds; the rest leave the multipliers room to settle.
constexpr int kMaxAugmentedLagrangianRounds = 40;
// The penalty grows this much in a round whose violation did not fall below a quarter of the
// last round's: progress that slow means the multipliers alone will not close the gap.
constexpr double kPenaltyGrowth = 10.0;
constexpr double kViolationShrink = 0.25;
// The penalty's cap, below double's 1 / epsilon (4.5e15) times the energy's scale, so that
// the energy is never rounded out of a sum with the penalty terms.
constexpr double kMaxPenalty = 1e14;
// The progress display is told every this many iterations.
constexpr int kProgressEvery = 10;

// Refinement (extra samples where the exact check finds a limit broken between the samples):
// only for a violation a stretch of more than 0.1 % would fix (less the stretch does
// unnoticed), at most this many times and this many extra samples a piece, so that a
// violation the samples cannot catch costs a bounded amount of work.
constexpr double kWorthRefining = 1.001;
constexpr int kMaxRefinements = 3;
constexpr int kMaxExtraSamplesPerPiece = 4;

// Stretching: at most this many rounds; the nudge past the exact ratio (for a trajectory whose
// moving ends keep it from scaling exactly) grows 4x a round from 1e-7, so that the budget,
// long before this cap, ends a stretch that cannot succeed (the nudge doubles the durations
// by round 12).
constexpr int kMaxStretchRounds = 60;
constexpr double kStretchNudge = 1e-7;
constexpr double kStretchNudgeGrowth = 4.0;

// The shortest feasible time of a fixed-time message: the bracket grows 1.5x until feasible,
// then bisection to 1e-6 relative (finer than the message's millisecond below 1000 s), in at
// most 40 halvings (1.5 * 2^-40 is far below 1e-6). kTotal's: an optimisation where time dominates.
constexpr double kBracketGrowth = 1.5;
constexpr int kMaxBisections = 40;
constexpr double kShortestDurationTolerance = 1e-6;
constexpr double kFastestRho = 1e4;

// The first guess of the durations: each leg at half the speed limit (1 m/s without one) and
// at least the rest-to-rest time sqrt(4 d / a) at half the acceleration limit (2 m/s^2
// without one), and no shorter than 0.5 s: a start of the right size (a rest-to-rest piece so
// timed peaks at 0.94 of the speed limit and 0.72 of the acceleration limit).
constexpr double kInitialLimitFraction = 0.5;
constexpr double kDefaultCruise_mps = 1.0;
constexpr double kDefaultAccel_mps2 = 2.0;
constexpr double kShortestInitialPiece_s = 0.5;

void requireBoundaryWithinLimits(const BoundaryState& state, const char* which, const Limits& limits) {
  for (int kind = 0; kind <= kVerticalAccel; ++kind) {
    const double limit = limitOf(limits, kind);
    const LimitKindInfo& info = kLimitKindInfo[kind];
    const double value = masked(info.order == 1 ? state.velocity : state.acceleration, info.axes).norm();
    if (limit > 0.0 && value > limit * (1.0 + kLimitSlack))
      throw InputError(std::string("limits.") + info.field + ": " + formatNumber(limit) + " is below the " + which + "'s " +
                       formatNumber(value) + ": no trajectory can start or end there");
  }
  const double thrust = (state.acceleration - gravity_W()).norm();
  if (limits.thrust_max_mps2 > 0.0 && thrust > limits.thrust_max_mps2 * (1.0 + kLimitSlack))
    throw InputError("limits.thrust_max_mps2: " + formatNumber(limits.thrust_max_mps2) + " is below the " + which +
                     "'s thrust " + formatNumber(thrust));
  if (limits.thrust_min_mps2 > 0.0 && thrust < limits.thrust_min_mps2 * (1.0 - kLimitSlack))
    throw InputError("limits.thrust_min_mps2: " + formatNumber(limits.thrust_min_mps2) + " is above the " + which +
                     "'s thrust " + formatNumber(thrust));
}

void validate(const PlanProblem& problem) {
  const int pieces = static_cast<int>(problem.waypoints.cols()) + 1;
  if (pieces > kMaxPieces)
    throw InputError("waypoints: " + std::to_string(pieces - 1) + " waypoints exceed the budget of " +
                     std::to_string(kMaxPieces - 1) + " (" + std::to_string(kMaxPieces) + " pieces)");
  if (problem.periodic && pieces < 2) throw InputError("waypoints: a periodic trajectory needs at least one waypoint");
  if (!problem.waypoints.allFinite() || !problem.head.position.allFinite() || !problem.head.velocity.allFinite() ||
      !problem.head.acceleration.allFinite() || !problem.tail.position.allFinite() || !problem.tail.velocity.allFinite() ||
      !problem.tail.acceleration.allFinite())
    throw InputError("waypoints, start, goal: every value must be finite");
  if (problem.free_waypoints && !(problem.free_radius_m > 0.0 && problem.free_radius_m <= kMaxFreeRadius_m))
    throw InputError("free_waypoints_radius_m: must be in (0, " + formatNumber(kMaxFreeRadius_m) + "], got " +
                     formatNumber(problem.free_radius_m));
  if (problem.free_waypoints) {  // free waypoints must not be able to meet (a piece of zero length)
    for (int i = 0; i < pieces; ++i) {
      const Eigen::Vector3d a = i == 0 ? problem.head.position : problem.waypoints.col(i - 1);
      const Eigen::Vector3d b = i == pieces - 1 ? (problem.periodic ? problem.head.position : problem.tail.position) : problem.waypoints.col(i);
      const double room = (b - a).norm() / ((i == 0 || i == pieces - 1) ? 1.0 : 2.0);
      if (!(problem.free_radius_m < room))
        throw InputError("free_waypoints_radius_m: " + formatNumber(problem.free_radius_m) + " m lets the ends of piece " +
                         std::to_string(i) + " (" + formatNumber(std::round((b - a).norm() * 1000.0) / 1000.0) +
                         " m apart) meet: use less than " + formatNumber(std::floor(room * 1000.0) / 1000.0) + " m");
    }
  }
  if (problem.samples_per_piece < kMinSamplesPerPiece || problem.samples_per_piece > kMaxSamplesPerPiece)
    throw InputError("samples_per_piece: must be in [" + std::to_string(kMinSamplesPerPiece) + ", " +
                     std::to_string(kMaxSamplesPerPiece) + "], got " + std::to_string(problem.samples_per_piece));
  if (problem.time_mode == TimeMode::kFixed) {
    if (problem.durations.size() != pieces)
      throw InputError("time.durations_s: " + std::to_string(problem.durations.size()) + " durations for " +
                       std::to_string(pieces) + " pieces (waypoints + 1)");
    for (int i = 0; i < pieces; ++i)
      if (!(problem.durations(i) > 0.0) || !(problem.durations(i) <= kMaxDuration_s))
        throw InputError("time.durations_s[" + std::to_string(i) + "]: must be in (0, " + formatNumber(kMaxDuration_s) +
                         "], got " + formatNumber(problem.durations(i)));
    if (!(problem.durations.sum() <= kMaxDuration_s))
      throw InputError("time.durations_s: their sum " + formatNumber(problem.durations.sum()) + " s exceeds the budget of " +
                       formatNumber(kMaxDuration_s) + " s");
  }
  if (problem.time_mode == TimeMode::kTotal && !(problem.total_duration_s > 0.0 && problem.total_duration_s <= kMaxDuration_s))
    throw InputError("time.total_s: must be in (0, " + formatNumber(kMaxDuration_s) + "], got " +
                     formatNumber(problem.total_duration_s));
  if (!(problem.rho > 0.0 && std::isfinite(problem.rho))) throw InputError("time.rho: must be > 0, got " + formatNumber(problem.rho));
  for (int kind = 0; kind < kLimitKinds; ++kind) {
    const double limit = limitOf(problem.limits, kind);
    if (!(limit >= 0.0) || !std::isfinite(limit))
      throw InputError(std::string("limits.") + kLimitKindInfo[kind].field + ": must be >= 0, got " + formatNumber(limit));
  }
  const Limits& l = problem.limits;
  if (l.thrust_max_mps2 > 0.0 && !(l.thrust_max_mps2 > kGravity_mps2))
    throw InputError("limits.thrust_max_mps2: must exceed gravity (9.81) to hover, got " + formatNumber(l.thrust_max_mps2));
  if (l.thrust_min_mps2 > 0.0 && !(l.thrust_min_mps2 < kGravity_mps2))
    throw InputError("limits.thrust_min_mps2: must be below gravity (9.81) to hover, got " + formatNumber(l.thrust_min_mps2));
  if (!problem.periodic) {
    requireBoundaryWithinLimits(problem.head, "start", l);
    requireBoundaryWithinLimits(problem.tail, "goal", l);
  }
  // A path the speed limit cannot cover within the budget: refused before any work.
  if (l.max_speed_mps > 0.0) {
    double length = 0.0;
    Eigen::Vector3d previous = problem.head.position;
    for (int i = 0; i < problem.waypoints.cols(); ++i) length += (problem.waypoints.col(i) - previous).norm(), previous = problem.waypoints.col(i);
    length += ((problem.periodic ? problem.head.position : problem.tail.position) - previous).norm();
    if (length / l.max_speed_mps > kMaxDuration_s)
      throw InputError("limits.max_speed_mps: " + formatNumber(l.max_speed_mps) + " m/s over the " + formatNumber(std::round(length)) +
                       " m path needs more than the budget of " + formatNumber(kMaxDuration_s) + " s");
  }
}

void requireWithinBudget(double total_s, const char* why) {
  if (!(total_s <= kMaxDuration_s))
    throw InputError("the trajectory would last " + formatNumber(total_s) + " s, above the budget of " + formatNumber(kMaxDuration_s) +
                     " s" + why);
}

Eigen::VectorXd initialDurations(const PlanProblem& problem) {
  const int pieces = static_cast<int>(problem.waypoints.cols()) + 1;
  Eigen::Matrix3Xd points(3, pieces + 1);
  points.col(0) = problem.head.position;
  points.middleCols(1, pieces - 1) = problem.waypoints;
  points.col(pieces) = problem.periodic ? problem.head.position : problem.tail.position;
  const Limits& limits = problem.limits;
  const double cruise = limits.max_speed_mps > 0.0 ? kInitialLimitFraction * limits.max_speed_mps : kDefaultCruise_mps;
  const double accel = limits.max_accel_mps2 > 0.0 ? kInitialLimitFraction * limits.max_accel_mps2 : kDefaultAccel_mps2;
  Eigen::VectorXd durations(pieces);
  for (int i = 0; i < pieces; ++i) {
    const double distance = (points.col(i + 1) - points.col(i)).norm();
    durations(i) = std::max({kShortestInitialPiece_s, distance / cruise, std::sqrt(4.0 * distance / accel)});
  }
  if (problem.time_mode == TimeMode::kFixed) durations = problem.durations;
  if (problem.time_mode == TimeMode::kTotal) durations *= problem.total_duration_s / durations.sum();
  return durations;
}

// Uniform stretching until no limit is broken. Returns false if it could not (rounds or budget).
bool stretchUntilFeasible(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, PlanInfo& info,
                          std::vector<LimitViolation>& remaining) {
  for (int round = 0; round < kMaxStretchRounds; ++round) {
    if (round > 0) remaining = violations(minco.trajectory(), problem.limits);  // round 0: the caller's
    if (remaining.empty()) return true;
    double factor = 1.0;
    for (const LimitViolation& v : remaining) factor = std::max(factor, neededStretch(minco.trajectory(), v));
    // Just past what the exact ratios ask, and at least a little more each round.
    factor = std::max(factor, 1.0) * (1.0 + kStretchNudge * std::pow(kStretchNudgeGrowth, round));
    if (minco.durations().sum() * factor > kMaxDuration_s) return false;
    const Eigen::VectorXd durations = minco.durations() * factor;
    solveMinco(minco, problem, waypoints, durations);
    info.stretch_factor *= factor;
    ++info.stretch_rounds;
    if (problem.progress) problem.progress({"stretching", round + 1, 0.0, remaining.front().extremum.value / remaining.front().limit - 1.0});
  }
  remaining = violations(minco.trajectory(), problem.limits);
  return remaining.empty();
}

// stretchUntilFeasible, or InputError saying which limit (or the budget) stopped it.
void stretchOrThrow(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, PlanInfo& info,
                    std::vector<LimitViolation>& remaining) {
  if (stretchUntilFeasible(minco, problem, waypoints, info, remaining)) return;
  if (remaining.empty())
    throw InputError("the limits need a trajectory longer than the budget of " + formatNumber(kMaxDuration_s) + " s");
  const LimitViolation& v = remaining.front();
  throw InputError(describeViolation(v.kind, v.extremum, v.limit) + ": stretching the durations did not meet the limit");
}

struct Optimised {
  Eigen::VectorXd durations;
  Eigen::Matrix3Xd waypoints;
  PlanInfo info;
  std::vector<LimitViolation> remaining;  // what the exact check still finds broken
};

Optimised optimise(const PlanProblem& problem, const Clock::time_point& started) {
  Optimised out;
  PlanObjective objective(problem);
  Eigen::VectorXd z = objective.initialPoint(initialDurations(problem));
  Eigen::VectorXd scratch;
  const double f0 = objective.evaluate(z, scratch);
  objective.setPenalty(std::max(1.0, std::isfinite(f0) ? std::abs(f0) : 1.0));
  int iterations = 0, outer = 0;
  bool converged = false;
  std::string message;
  double previous_violation = INFINITY;
  const LbfgsCost cost = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) { return objective.evaluate(x, g); };
  LbfgsProgress report;
  if (problem.progress)
    report = [&](int inner) {
      if ((iterations + inner) % kProgressEvery == 0)
        problem.progress({"optimising", iterations + inner,
                          std::chrono::duration<double>(Clock::now() - started).count(), objective.maxSampledViolation()});
    };
  LbfgsSettings settings;
  LbfgsWorkspace workspace;
  // Augmented-Lagrangian rounds until the sampled limits are met and the iterate is stationary.
  auto solve = [&] {
    converged = false;
    for (int round = 0; round < kMaxAugmentedLagrangianRounds; ++round, ++outer) {
      settings.max_iterations = problem.max_iterations - iterations;
      const LbfgsInfo inner = lbfgsMinimise(cost, z, settings, workspace, report);
      const bool inner_converged = lbfgsConverged(inner.status);
      const std::string inner_message = lbfgsStatusMessage(inner.status);
      iterations += inner.iterations;
      objective.evaluate(z, scratch);  // the constraint values at the accepted point
      const double violation = objective.violation();
      if (!objective.constrainedAtAll()) {
        converged = inner_converged;
        message = inner_message;
        return;
      }
      if (inner_converged && violation <= kFeasibilityTolerance) {
        converged = true;
        message = inner_message + "; sampled limits met";
        return;
      }
      if (iterations >= problem.max_iterations || (!inner_converged && inner.iterations == 0)) {
        char text[160];
        if (violation > kFeasibilityTolerance)
          std::snprintf(text, sizeof text, "%s after %d iterations; sampled limits off by %.3g (relative)", inner_message.c_str(),
                        iterations, violation);
        else
          std::snprintf(text, sizeof text, "%s after %d iterations", inner_message.c_str(), iterations);
        message = text;
        return;
      }
      // Multiplier update, and a larger penalty when the violation did not shrink enough.
      objective.updateMultipliers();
      if (violation > kViolationShrink * previous_violation)
        objective.setPenalty(std::min(objective.penalty() * kPenaltyGrowth, kMaxPenalty));
      previous_violation = violation;
      message = "augmented Lagrangian rounds exhausted; sampled limits off by " + formatNumber(violation);
    }
  };
  // Where the exact check finds a limit broken between the samples, sample there too and
  // solve again (warm), so that the stretch after the optimiser stays small.
  MinimumJerk minco;
  for (int refinement = 0;; ++refinement) {
    solve();
    objective.unpack(z, out.durations, out.waypoints);
    if (problem.free_waypoints)  // the ball exactly, not to the optimiser's tolerance
      for (int i = 0; i < out.waypoints.cols(); ++i) {
        const Eigen::Vector3d d = out.waypoints.col(i) - problem.waypoints.col(i);
        if (d.norm() > problem.free_radius_m) out.waypoints.col(i) = problem.waypoints.col(i) + problem.free_radius_m / d.norm() * d;
      }
    solveMinco(minco, problem, out.waypoints, out.durations);
    out.remaining = violations(minco.trajectory(), problem.limits);
    const Trajectory trajectory = minco.trajectory();
    std::vector<const LimitViolation*> worth;
    for (const LimitViolation& v : out.remaining)
      if (neededStretch(trajectory, v) > kWorthRefining) worth.push_back(&v);
    if (worth.empty() || !converged || refinement >= kMaxRefinements ||
        objective.extraSamples() + static_cast<int>(worth.size()) > kMaxExtraSamplesPerPiece * (problem.waypoints.cols() + 1))
      break;
    for (const LimitViolation* violation : worth) {
      const LimitViolation& v = *violation;
      const int piece = trajectory.pieceAt(v.extremum.time_s);
      const double T = trajectory.durations()[piece];
      objective.addSample(piece, std::clamp((v.extremum.time_s - trajectory.pieceStart(piece)) / T, 0.0, 1.0));
    }
    previous_violation = INFINITY;
  }
  out.info.status = converged ? PlanStatus::kConverged : PlanStatus::kNotConverged;
  out.info.solver_message = message;
  out.info.iterations = iterations;
  out.info.outer_iterations = outer + 1;
  out.info.evaluations = objective.evaluations();
  return out;
}

void finish(PlanResult& result, const MinimumJerk& minco, const PlanProblem& problem) {
  result.trajectory = minco.trajectory();
  result.info.extrema = trajectoryExtrema(result.trajectory);
  result.info.energy = minco.energy();
  result.head = minco.joint(0);
  result.tail = minco.joint(minco.pieces());
  result.info.binding.clear();
  for (int kind = 0; kind < kLimitKinds; ++kind) {
    const double limit = limitOf(problem.limits, kind);
    if (limit <= 0.0) continue;
    const Extremum& e = extremumOf(result.info.extrema, kind);
    if (binding(kind, e.value, limit)) result.info.binding.push_back({kLimitKindInfo[kind].field, e.value, limit, e.time_s});
  }
}

// The shortest feasible duration, for the message of a fixed or total time that is too short.
double shortestFeasibleDuration(const PlanProblem& problem, const Eigen::VectorXd& durations, const Eigen::Matrix3Xd& waypoints) {
  MinimumJerk minco;
  if (problem.time_mode == TimeMode::kFixed) {
    // With the given proportions: the least uniform stretch that meets every limit.
    auto feasible = [&](double k) {
      solveMinco(minco, problem, waypoints, durations * k);
      return violations(minco.trajectory(), problem.limits).empty();
    };
    double high = 1.0;
    while (!feasible(high)) {
      high *= kBracketGrowth;
      if (durations.sum() * high > kMaxDuration_s) return INFINITY;
    }
    double low = high / kBracketGrowth;
    for (int i = 0; i < kMaxBisections && high - low > kShortestDurationTolerance * high; ++i)
      (feasible(0.5 * (low + high)) ? high : low) = 0.5 * (low + high);
    return durations.sum() * high;
  }
  // Total: the fastest the limits allow, as an optimisation dominated by time.
  PlanProblem fastest = problem;
  fastest.time_mode = TimeMode::kOptimise;
  fastest.rho = kFastestRho;
  fastest.progress = nullptr;
  try {
    return planTrajectory(fastest).trajectory.duration();
  } catch (const InputError&) {
    return INFINITY;
  }
}

}  // namespace

const char* planStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kConverged: return "converged";
    case PlanStatus::kNotConverged: return "not-converged";
    case PlanStatus::kNothingToSolve: return "nothing-to-solve";
  }
  return "unknown";
}

PlanResult stretchPlan(const PlanProblem& problem, const PlanResult& plan, double factor) {
  PlanResult result = plan;
  MinimumJerk minco;
  const Eigen::VectorXd durations =
      Eigen::Map<const Eigen::VectorXd>(plan.trajectory.durations().data(), plan.trajectory.pieces()) * factor;
  requireWithinBudget(durations.sum(), "");
  solveMinco(minco, problem, plan.waypoints, durations);
  result.info.stretch_factor *= factor;
  ++result.info.stretch_rounds;
  std::vector<LimitViolation> remaining = violations(minco.trajectory(), problem.limits);
  stretchOrThrow(minco, problem, plan.waypoints, result.info, remaining);
  finish(result, minco, problem);
  return result;
}

PlanResult planTrajectory(const PlanProblem& problem) {
  const auto started = Clock::now();
  validate(problem);
  PlanResult result;
  const bool anything_free = problem.time_mode != TimeMode::kFixed || problem.free_waypoints;
  Eigen::VectorXd durations = initialDurations(problem);
  result.waypoints = problem.waypoints;
  MinimumJerk minco;
  std::vector<LimitViolation> remaining;
  if (anything_free) {
    Optimised optimised = optimise(problem, started);
    durations = optimised.durations;
    result.waypoints = optimised.waypoints;
    result.info = optimised.info;
    remaining = std::move(optimised.remaining);
    solveMinco(minco, problem, result.waypoints, durations);
  } else {
    result.info.status = PlanStatus::kNothingToSolve;
    solveMinco(minco, problem, result.waypoints, durations);
    remaining = violations(minco.trajectory(), problem.limits);
  }

  if (!remaining.empty()) {
    if (problem.time_mode != TimeMode::kOptimise) {
      const LimitViolation& v = remaining.front();
      const double shortest = shortestFeasibleDuration(problem, durations, result.waypoints);
      std::string text = describeViolation(v.kind, v.extremum, v.limit) +
                         (problem.time_mode == TimeMode::kFixed ? " with the fixed durations" : " within time.total_s");
      if (std::isfinite(shortest))
        text += ": the shortest feasible " + std::string(problem.time_mode == TimeMode::kFixed ? "total of these durations (scaled alike)"
                                                                                               : "total time") +
                " is about " + formatNumber(std::ceil(shortest * 1000.0) / 1000.0) + " s";
      else
        text += ": no feasible duration within the budget of " + formatNumber(kMaxDuration_s) + " s";
      throw InputError(text);
    }
    stretchOrThrow(minco, problem, result.waypoints, result.info, remaining);
  }
  requireWithinBudget(minco.durations().sum(), " (limits too tight, or time.rho too small)");
  finish(result, minco, problem);
  result.info.solve_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace coni::minco
