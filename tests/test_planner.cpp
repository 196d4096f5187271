// Time allocation with limits: closed-form optima, stationarity, limits that hold between
// samples, and the errors for problems that cannot be solved.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coni/common/error.hpp"
#include "coni/minco/planner.hpp"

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
  EXPECT_EQ(result.info.status, PlanStatus::kSolved);
  EXPECT_NEAR(result.trajectory.duration(), std::pow(3600.0 * distance * distance / problem.rho, 1.0 / 6.0), 1e-5);
}

TEST(Planner, AnActiveSpeedLimitSetsTheDuration) {
  // The rest-to-rest quintic peaks at 1.875 D / T mid-way; with rho large the limit is active.
  PlanProblem problem = restToRest({0.0, 0.0, 0.0}, {4.0, 0.0, 0.0});
  problem.rho = 1e4;
  problem.limits.max_speed_mps = 1.0;
  const PlanResult result = planTrajectory(problem);
  EXPECT_NEAR(result.trajectory.duration(), 1.875 * 4.0 / 1.0, 1e-4);
  EXPECT_LE(result.info.extrema.speed_mps.value, 1.0 * (1 + 1e-9));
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

TEST(Planner, PeriodicTrajectoriesCloseInPositionVelocityAndAcceleration) {
  PlanProblem problem = restToRest({1.5, 0.0, 1.5}, {1.5, 0.0, 1.5});
  problem.periodic = true;
  problem.waypoints.resize(3, 3);
  problem.waypoints << 0.0, -1.5, 0.0, 1.5, 0.0, -1.5, 1.5, 1.5, 1.5;
  problem.limits.max_speed_mps = 1.0;
  const PlanResult result = planTrajectory(problem);
  const Trajectory& t = result.trajectory;
  for (int order = 0; order <= 2; ++order)
    EXPECT_LT((t.evaluate(0.0, order) - t.evaluate(t.duration(), order)).norm(), 1e-9) << order;
  EXPECT_GT(t.evaluate(0.0, 1).norm(), 0.1);  // a lap does not stop at its seam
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

}  // namespace
}  // namespace coni::minco
