// Time allocation with limits: closed-form optima, stationarity, limits that hold between
// samples (kinematic, thrust and tilt rate, checked against the full flatness map on a dense
// grid), a lap continuous through snap at its seam, honest statuses, and the errors for
// problems that cannot be solved or are over a budget.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <functional>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"
#include "coni/flatness/flatness.hpp"
#include "coni/minco/planner.hpp"
#include "coni/trajectories/spec.hpp"
#include "support/uniform.hpp"

namespace coni::minco {
namespace {

PlanProblem restToRest(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  PlanProblem problem;
  problem.head.position = from;
  problem.tail.position = to;
  problem.waypoints.resize(3, 0);
  return problem;
}

TEST(Planner, OnePieceWithoutLimitsHasTheClosedFormOptimalDuration) {
  // Rest to rest over a distance D in time T costs 720 D^2 / T^5 in jerk; plus rho T, the
  // optimum is T* = (3600 D^2 / rho)^(1/6).
  PlanProblem problem = restToRest({-4.0, 0.0, 2.0}, {0.0, 0.0, 0.0});
  problem.rho = 50.0;
  const double distance = std::sqrt(20.0);
  const PlanResult result = planTrajectory(problem);
  EXPECT_EQ(result.info.status, PlanStatus::kConverged) << result.info.solver_message;
  EXPECT_NEAR(result.trajectory.duration(), std::pow(3600.0 * distance * distance / problem.rho, 1.0 / 6.0), 1e-5);
}

TEST(Planner, AnActiveSpeedLimitSetsTheDuration) {
  // The rest-to-rest quintic peaks at 1.875 D / T mid-way; with rho large the limit is active.
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.rho = 1e4;
  problem.limits.max_speed_mps = 1.0;
  const PlanResult result = planTrajectory(problem);
  EXPECT_NEAR(result.trajectory.duration(), 1.875 * 4.0 / 1.0, 1e-4)
      << result.info.solver_message << " stretch " << result.info.stretch_factor << " it " << result.info.iterations
      << " outer " << result.info.outer_iterations << " max speed " << result.info.extrema.speed_mps.value;
  EXPECT_LE(result.info.extrema.speed_mps.value, 1.0 * (1 + 1e-9));
  // The binding limit is reported where it binds: the speed, at the middle of the line (the
  // quintic's peak), where the trajectory's own speed is the limit.
  ASSERT_EQ(result.info.binding.size(), 1u);
  const BindingLimit& binding = result.info.binding.front();
  EXPECT_EQ(binding.field, "max_speed_mps");
  EXPECT_NEAR(binding.time_s, 0.5 * result.trajectory.duration(), 1e-3);
  EXPECT_NEAR(result.trajectory.evaluate(binding.time_s, 1).norm(), 1.0, 1e-6);
  EXPECT_NEAR(binding.value, 1.0, 1e-6);
}

TEST(Planner, TheOptimumIsStationaryInTheDurations) {
  // A check independent of Ipopt's own measure: central differences of the objective at the
  // returned durations vanish (relative to the objective's scale).
  PlanProblem problem = restToRest({0.0, 0.0, 1.0}, {3.0, 1.0, 1.0});
  problem.waypoints.resize(3, 2);
  problem.waypoints << 1.0, 2.0, 2.0, -1.0, 1.5, 0.5;
  problem.rho = 20.0;
  const PlanResult result = planTrajectory(problem);
  const Eigen::VectorXd T = Eigen::Map<const Eigen::VectorXd>(result.trajectory.durations().data(), 3);
  auto objective = [&](const Eigen::VectorXd& durations) {
    MinimumJerk minco;
    minco.solve(problem.head, problem.tail, problem.waypoints, durations);
    return minco.energy() + problem.rho * durations.sum();
  };
  const double scale = objective(T);
  for (int i = 0; i < 3; ++i) {
    Eigen::VectorXd plus = T, minus = T;
    plus(i) += 1e-5;
    minus(i) -= 1e-5;
    EXPECT_LT(std::abs(objective(plus) - objective(minus)) / 2e-5, 1e-4 * scale) << i;
  }
}

TEST(Planner, LimitsHoldEverywhereAfterOptimisationOnRandomProblems) {
  std::mt19937_64 engine(21);
  std::uniform_real_distribution<double> uniform(-3.0, 3.0);
  for (int trial = 0; trial < 8; ++trial) {
    PlanProblem problem = restToRest({uniform(engine), uniform(engine), 2.0}, {uniform(engine), uniform(engine), 0.5});
    const int waypoints = 1 + trial % 4;
    problem.waypoints.resize(3, waypoints);
    for (int i = 0; i < waypoints; ++i) problem.waypoints.col(i) = Eigen::Vector3d(uniform(engine), uniform(engine), 1.0 + 0.3 * uniform(engine));
    problem.rho = 100.0;
    problem.limits.max_speed_mps = 1.5;
    problem.limits.max_accel_mps2 = 2.0;
    problem.limits.max_vertical_speed_mps = 0.8;
    problem.samples_per_piece = 4;  // coarse on purpose: the stretch step must catch what it misses
    const PlanResult result = planTrajectory(problem);
    const TrajectoryExtrema& e = result.info.extrema;
    EXPECT_LE(e.speed_mps.value, 1.5 * (1 + 1e-9)) << trial;
    EXPECT_LE(e.accel_mps2.value, 2.0 * (1 + 1e-9)) << trial;
    EXPECT_LE(e.vertical_speed_mps.value, 0.8 * (1 + 1e-9)) << trial;
    EXPECT_TRUE(firstViolation(e, problem.limits).empty());
  }
}

TEST(Planner, FixedTotalDurationIsKept) {
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {2.0, 0.0, 0.0});
  problem.waypoints = Eigen::Vector3d(1.0, 1.0, 0.0);
  problem.time_mode = TimeMode::kTotal;
  problem.total_duration_s = 6.0;
  const PlanResult result = planTrajectory(problem);
  EXPECT_NEAR(result.trajectory.duration(), 6.0, 1e-8);
}

TEST(Planner, ALapIsContinuousThroughSnapAtItsSeam) {
  // The seam of a planned lap is as smooth as any joint: position to snap agree across it to
  // round-off, so the body rates and thrust have no step at the wrap.
  PlanProblem problem = restToRest({1.5, 0.0, 1.5}, {1.5, 0.0, 1.5});
  problem.periodic = true;
  problem.waypoints.resize(3, 3);
  problem.waypoints << 0.0, -1.5, 0.0, 1.5, 0.0, -1.5, 1.5, 1.5, 1.5;
  problem.limits.max_speed_mps = 1.0;
  const PlanResult result = planTrajectory(problem);
  EXPECT_EQ(result.info.status, PlanStatus::kConverged) << result.info.solver_message;
  const Trajectory& t = result.trajectory;
  for (int order = 0; order <= 4; ++order) {
    const Eigen::Vector3d start = t.evaluate(0.0, order), end = t.evaluate(t.duration(), order);
    EXPECT_LT((start - end).norm(), 1e-10 * (1.0 + start.norm())) << order;
  }
  EXPECT_GT(t.evaluate(0.0, 1).norm(), 0.1);  // a lap does not stop at its seam
  EXPECT_LT((result.head.velocity - t.evaluate(0.0, 1)).norm(), 1e-12);
}

TEST(Planner, ThrustAndTiltRateLimitsHoldEverywhereOnRandomProblemsWithTightLimits) {
  // Tight thrust and roll/pitch-rate limits, a fast time weight and coarse samples: the
  // result keeps T in [T_min, T_max] and sqrt(wx^2 + wy^2) <= r at every point of a 1 ms grid,
  // computed with the full flatness map (any yaw: the tilt rate does not depend on it).
  std::mt19937_64 engine(31);
  std::uniform_real_distribution<double> uniform(-3.0, 3.0);
  for (int trial = 0; trial < 6; ++trial) {
    PlanProblem problem = restToRest({uniform(engine), uniform(engine), 2.0}, {uniform(engine), uniform(engine), 0.5});
    const int waypoints = 1 + trial % 3;
    problem.waypoints.resize(3, waypoints);
    for (int i = 0; i < waypoints; ++i) problem.waypoints.col(i) = Eigen::Vector3d(uniform(engine), uniform(engine), 1.0 + 0.3 * uniform(engine));
    problem.periodic = trial % 2 == 1;
    problem.rho = 500.0;
    problem.limits.thrust_min_mps2 = 8.5;
    problem.limits.thrust_max_mps2 = 11.5;
    problem.limits.max_tilt_rate_radps = 0.6;
    problem.samples_per_piece = 3;
    const PlanResult result = planTrajectory(problem);
    const Trajectory& t = result.trajectory;
    double lowest = INFINITY, highest = 0.0, fastest = 0.0;
    for (double time = 0.0; time <= t.duration(); time += 1e-3) {
      flatness::FlatOutput flat;
      flat.acceleration = t.evaluate(time, 2);
      flat.jerk = t.evaluate(time, 3);
      const flatness::FlatState state = flatness::flatToState(flat, time);
      lowest = std::min(lowest, state.thrust_mps2);
      highest = std::max(highest, state.thrust_mps2);
      fastest = std::max(fastest, state.rate_B_radps.head<2>().norm());
    }
    EXPECT_GE(lowest, 8.5 * (1 - 1e-9)) << trial;
    EXPECT_LE(highest, 11.5 * (1 + 1e-9)) << trial;
    EXPECT_LE(fastest, 0.6 * (1 + 1e-9)) << trial;
    EXPECT_TRUE(firstViolation(result.info.extrema, problem.limits).empty()) << trial;
    // The limits bind: a fast time weight drives the trajectory onto one of them.
    EXPECT_FALSE(result.info.binding.empty()) << trial;
  }
}

TEST(Planner, FreeWaypointsNeverCostMore) {
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.waypoints = Eigen::Vector3d(2.0, 1.5, 0.0);
  auto cost = [&](const PlanResult& r) { return r.info.energy + problem.rho * r.trajectory.duration(); };
  const double fixed = cost(planTrajectory(problem));
  problem.free_waypoints = true;
  const PlanResult moved = planTrajectory(problem);
  EXPECT_LT(cost(moved), fixed);
  EXPECT_LT(std::abs(moved.waypoints(1, 0)), 1.5);  // it pulls the waypoint toward the straight line
  // ... as far as it may (1 m): the optimum is on the ball's surface, towards the line.
  const double moved_by = (moved.waypoints.col(0) - problem.waypoints.col(0)).norm();
  EXPECT_LE(moved_by, 1.0 + 1e-12);
  EXPECT_GT(moved_by, 0.99);
  EXPECT_EQ(moved.info.status, PlanStatus::kConverged) << moved.info.solver_message;
  // With room to spare (but less than the 2 m to either end) it reaches the straight line,
  // where the unconstrained optimum is.
  problem.free_radius_m = 1.9;
  EXPECT_LT(std::abs(planTrajectory(problem).waypoints(1, 0)), 1e-3);
  // A radius that would let a waypoint reach its neighbour is refused.
  problem.free_radius_m = 2.6;
  EXPECT_THROW(planTrajectory(problem), InputError);
}

TEST(Planner, ImpossibleProblemsNameTheFieldAndValue) {
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.head.velocity = {2.0, 0.0, 0.0};
  problem.limits.max_speed_mps = 1.0;
  try {
    planTrajectory(problem);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("limits.max_speed_mps"), std::string::npos) << error.what();
  }
  problem.head.velocity.setZero();
  problem.time_mode = TimeMode::kFixed;
  problem.durations = Eigen::VectorXd::Constant(1, 2.0);  // 1.875 * 4 / 2 = 3.75 m/s > 1
  EXPECT_THROW(planTrajectory(problem), InputError);
  problem.durations = Eigen::VectorXd::Constant(1, -1.0);
  EXPECT_THROW(planTrajectory(problem), InputError);
  problem.durations = Eigen::VectorXd::Constant(2, 1.0);  // two durations for one piece
  EXPECT_THROW(planTrajectory(problem), InputError);
}

std::string errorOf(const PlanProblem& problem) {
  try {
    planTrajectory(problem);
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

double numberAfter(const std::string& text, const std::string& marker) {
  const std::size_t at = text.find(marker);
  return at == std::string::npos ? NAN : std::stod(text.substr(at + marker.size()));
}

TEST(Planner, ATotalTimeTooShortNamesTheBindingLimitAndTheShortestFeasibleTime) {
  // A 4 m rest-to-rest line in 1 s needs 7.5 m/s; with 1 m/s the message names the speed
  // limit at a time within the 1 s, and the shortest feasible total (7.5 s, closed form).
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.time_mode = TimeMode::kTotal;
  problem.total_duration_s = 1.0;
  problem.limits.max_speed_mps = 1.0;
  const std::string message = errorOf(problem);
  EXPECT_NE(message.find("limits.max_speed_mps: 7.5 at t = 0.500 s exceeds 1 within time.total_s"), std::string::npos) << message;
  EXPECT_NEAR(numberAfter(message, "shortest feasible total time is about "), 7.5, 0.01) << message;
  // Fixed durations: the shortest total with their proportions.
  problem.time_mode = TimeMode::kFixed;
  problem.durations = Eigen::VectorXd::Constant(1, 2.0);
  const std::string fixed = errorOf(problem);
  EXPECT_NE(fixed.find("with the fixed durations"), std::string::npos) << fixed;
  EXPECT_NEAR(numberAfter(fixed, "is about "), 7.5, 0.01) << fixed;
}

TEST(Planner, WorkOverABudgetIsRefusedUpFrontWithTheLimitNamed) {
  std::mt19937_64 engine(11);
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.waypoints = test::uniformMatrix<Eigen::Matrix3Xd>(engine, 3, 1000);
  EXPECT_NE(errorOf(problem).find("waypoints: 1000 waypoints exceed the budget of 500"), std::string::npos) << errorOf(problem);
  problem.waypoints.resize(3, 0);
  problem.time_mode = TimeMode::kFixed;
  problem.durations = Eigen::VectorXd::Constant(1, 1e6);
  EXPECT_NE(errorOf(problem).find("time.durations_s[0]: must be in (0, 3600]"), std::string::npos) << errorOf(problem);
  problem.time_mode = TimeMode::kOptimise;
  problem.tail.position = {3000.0, 0.0, 0.0};
  problem.limits.max_speed_mps = 0.5;  // 3 km at 0.5 m/s: over an hour
  EXPECT_NE(errorOf(problem).find("budget of 3600 s"), std::string::npos) << errorOf(problem);
}

// The planner's errors name the problem's fields by the trajectory spec's keys (planner.hpp):
// every key an error of the planner names must be one the spec declares, so that a renamed
// spec key cannot leave the planner's messages pointing at nothing.
TEST(Planner, EveryKeyItsErrorsNameIsATrajectorySpecKey) {
  std::set<std::string> keys;
  for (const ConfigEntry& entry : configSchema(trajectories::TrajectorySpec{})) keys.insert(entry.path);
  std::vector<PlanProblem> problems;
  const auto add = [&](const std::function<void(PlanProblem&)>& change) {
    PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
    change(problem);
    problems.push_back(problem);
  };
  std::mt19937_64 engine(13);
  add([&](PlanProblem& p) { p.waypoints = test::uniformMatrix<Eigen::Matrix3Xd>(engine, 3, 1000); });
  add([](PlanProblem& p) { p.periodic = true; });
  add([](PlanProblem& p) { p.free_waypoints = true, p.free_radius_m = 1000.0; });
  add([](PlanProblem& p) { p.free_waypoints = true, p.free_radius_m = 4.5; });  // the 4 m piece's ends could meet
  add([](PlanProblem& p) { p.samples_per_piece = 1; });
  add([](PlanProblem& p) { p.time_mode = TimeMode::kFixed, p.durations = Eigen::VectorXd::Constant(2, 1.0); });
  add([](PlanProblem& p) { p.time_mode = TimeMode::kFixed, p.durations = Eigen::VectorXd::Constant(1, -1.0); });
  add([](PlanProblem& p) { p.time_mode = TimeMode::kTotal, p.total_duration_s = -1.0; });
  add([](PlanProblem& p) { p.rho = -1.0; });
  add([](PlanProblem& p) { p.limits.max_accel_mps2 = -1.0; });
  add([](PlanProblem& p) { p.limits.thrust_max_mps2 = 5.0; });
  add([](PlanProblem& p) { p.limits.thrust_min_mps2 = 12.0; });
  add([](PlanProblem& p) { p.head.velocity = {2.0, 0.0, 0.0}, p.limits.max_speed_mps = 1.0; });
  add([](PlanProblem& p) { p.tail.position = {3000.0, 0.0, 0.0}, p.limits.max_speed_mps = 0.5; });
  int named = 0;
  for (const PlanProblem& problem : problems) {
    const std::string message = errorOf(problem);
    ASSERT_NE(message, "no error") << "problem " << &problem - problems.data();
    // "KEY: ..." or "KEY[i]: ...", or "A, B, C: ..." for several keys at once.
    std::string head = message.substr(0, message.find(": "));
    std::stringstream list(head);
    for (std::string key; std::getline(list, key, ',');) {
      key.erase(0, key.find_first_not_of(' '));
      if (const std::size_t bracket = key.find('['); bracket != std::string::npos) key.erase(bracket);
      EXPECT_TRUE(keys.count(key)) << "'" << key << "' is not a trajectory-spec key, in: " << message;
      ++named;
    }
  }
  EXPECT_GE(named, static_cast<int>(problems.size()));
}

TEST(Planner, AnOptimiserStoppedEarlyIsReportedAsNotConvergedAndStillFeasible) {
  PlanProblem problem = restToRest({0.0, 0.0, 1.0}, {3.0, 1.0, 1.0});
  problem.waypoints = Eigen::Vector3d(1.5, 2.0, 1.5);
  problem.limits.max_speed_mps = 1.0;
  problem.rho = 1000.0;
  problem.max_iterations = 2;
  int progress_calls = 0;
  problem.progress = [&](const PlanProgress&) { ++progress_calls; };
  const PlanResult result = planTrajectory(problem);
  EXPECT_EQ(result.info.status, PlanStatus::kNotConverged);
  EXPECT_NE(result.info.solver_message.find("iteration limit"), std::string::npos) << result.info.solver_message;
  EXPECT_TRUE(firstViolation(result.info.extrema, problem.limits).empty());
  problem.max_iterations = 3000;
  EXPECT_EQ(planTrajectory(problem).info.status, PlanStatus::kConverged);
  EXPECT_GT(progress_calls, 0);  // the optimiser reports its progress (the CLI renders it)
}

}  // namespace
}  // namespace coni::minco
