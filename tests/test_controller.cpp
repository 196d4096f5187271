// The controller: converged SQP against Ipopt on the same NLP, the fallback on failures,
// the reference windows, and closed-loop tracking bounds against the world simulation.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "coni/common/rotation.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni::mpc {
namespace {

struct RandomCase {
  RelativeState estimate;
  FrameMotion imu;
  std::vector<StageReference> references;
};

RandomCase randomCase(std::mt19937_64& engine, int horizon) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RandomCase c;
  c.estimate.p_N_m = {-1.0 + 0.5 * u(engine), 0.5 * u(engine), 2.0 + 0.3 * u(engine)};
  c.estimate.v_N_mps = {0.5 * u(engine), 0.5 * u(engine), 0.2 * u(engine)};
  c.estimate.q_NB = quaternionFromRotationVector({0.2 * u(engine), 0.2 * u(engine), 0.5 * u(engine)});
  c.imu.rate_N_radps = {0.05 * u(engine), 0.05 * u(engine), 1.0 * u(engine)};
  c.imu.specific_force_N_mps2 = {0.5 * u(engine), 0.5 * u(engine), 9.81};
  c.references.resize(horizon + 1);
  for (auto& r : c.references) r.p_N_m = {-1.0, 0.0, 2.0};
  return c;
}

// The horizon's frames under a bounded beta hold, against the plain definition: the rate at
// every node is Omega + beta min(t, hold), each stage's beta carries its start node's rate to
// the next node's, and the W-fixed bias turns by the integral of that rate (a 1e-5 s midpoint
// sum here: its error, about 1e-11 rad, is far under the 1e-9 tolerance). A hold that is no
// multiple of the step (0.25 s) and one past the horizon (the paper's: frameAfter exactly).
TEST(Horizon, BetaHoldBoundsTheFrameRateAndTheWorldBiasTurnsByItsIntegral) {
  FrameMotion imu;
  imu.rate_N_radps = {0.05, -0.02, 0.4};
  imu.angular_accel_N_radps2 = {0.3, 0.1, -0.8};
  imu.specific_force_N_mps2 = {0.2, -0.1, 9.81};
  const Eigen::Vector3d world_bias_N_mps2(0.7, -0.4, 0.1);
  for (const double hold_s : {0.25, 0.0, std::numeric_limits<double>::infinity()}) {
    ControllerConfig config;
    config.beta_hold_s = hold_s;
    OptimalControlProblem ocp(config), turned(config);
    ocp.setFrame(imu);
    turned.setFrame(imu, world_bias_N_mps2);
    const double h = config.step_s;
    const auto rate_at = [&](double t) -> Eigen::Vector3d { return imu.rate_N_radps + std::min(t, hold_s) * imu.angular_accel_N_radps2; };
    for (int k = 0; k <= ocp.horizon(); ++k) {
      const double t = k * h;
      EXPECT_LT((ocp.frame(k).rate_N_radps - rate_at(t)).norm(), 1e-15) << hold_s << " " << k;
      if (k < ocp.horizon()) {
        EXPECT_LT((frameAfter(ocp.frame(k), h).rate_N_radps - rate_at(t + h)).norm(), 1e-14) << hold_s << " " << k;
      }
      if (std::isinf(hold_s)) {
        EXPECT_EQ(ocp.frame(k).rate_N_radps, frameAfter(imu, t).rate_N_radps) << k;
        EXPECT_EQ(ocp.frame(k).angular_accel_N_radps2, imu.angular_accel_N_radps2) << k;
      }
      Eigen::Vector3d theta = Eigen::Vector3d::Zero();
      const int pieces = static_cast<int>(std::lround((t + 0.5 * h) / 1e-5));
      for (int i = 0; i < pieces; ++i) theta += 1e-5 * rate_at((i + 0.5) * 1e-5);
      const Eigen::Vector3d expected = imu.specific_force_N_mps2 + world_bias_N_mps2 - quaternionFromRotationVector(-theta) * world_bias_N_mps2;
      EXPECT_LT((turned.frame(k).specific_force_N_mps2 - expected).norm(), 1e-9) << hold_s << " " << k;
    }
  }
}

TEST(Controller, ConvergedSqpAgreesWithIpopt) {
  std::mt19937_64 engine(41);
  ControllerConfig config;
  config.solver = "sqp";
  config.sqp_tolerance = 1e-11;
  for (int trial = 0; trial < 3; ++trial) {
    Controller sqp(config);
    const RandomCase c = randomCase(engine, sqp.horizon());
    SolveInfo info;
    const Command command = sqp.step(0.0, c.estimate, c.imu, c.references, info);
    ASSERT_EQ(info.status, SolveStatus::kSolved) << trial;

    OptimalControlProblem ocp(config);
    ocp.setFrame(c.imu);
    Plan guess;  // hover from the estimate: Ipopt starts from scratch, not from SQP's answer
    guess.resize(ocp.horizon());
    guess.x[0] = c.estimate.toVector();
    for (int k = 0; k < ocp.horizon(); ++k) {
      guess.u[k] = Command{}.toVector();
      guess.x[k + 1] = discreteStep(guess.x[k], guess.u[k], ocp.frame(k), config.step_s, config.substeps);
    }
    int iterations = 0;
    ASSERT_TRUE(solveWithIpopt(ocp, c.references, c.estimate.toVector(), guess, iterations, 1e-12)) << trial;
    const double ipopt_cost = ocp.cost(guess, c.references);
    EXPECT_LT((command.toVector() - guess.u[0]).cwiseAbs().maxCoeff(), 1e-4) << trial;
    EXPECT_NEAR(info.cost, ipopt_cost, 1e-6 * ipopt_cost) << trial;
  }
}

// Ipopt reads options from ./ipopt.opt unless told otherwise: a flight must not depend on the
// folder it runs in. One iteration at a loose tolerance would stop it far from the optimum.
TEST(Controller, IpoptReadsNoOptionsFileFromTheWorkingFolder) {
  std::mt19937_64 engine(43);
  ControllerConfig config;
  OptimalControlProblem ocp(config);
  const RandomCase c = randomCase(engine, ocp.horizon());
  ocp.setFrame(c.imu);
  auto solve = [&](Plan& plan) {
    plan.resize(ocp.horizon());
    plan.x[0] = c.estimate.toVector();
    for (int k = 0; k < ocp.horizon(); ++k) {
      plan.u[k] = Command{}.toVector();
      plan.x[k + 1] = discreteStep(plan.x[k], plan.u[k], ocp.frame(k), config.step_s, config.substeps);
    }
    int iterations = 0;
    return solveWithIpopt(ocp, c.references, c.estimate.toVector(), plan, iterations, 1e-10);
  };
  Plan here, elsewhere;
  ASSERT_TRUE(solve(here));
  const std::filesystem::path home = std::filesystem::current_path();
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / ("coni-ipopt-opt-" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "ipopt.opt") << "max_iter 1\ntol 1e-1\nprint_level 12\n";
  std::filesystem::current_path(folder);
  const bool solved = solve(elsewhere);
  std::filesystem::current_path(home);
  std::filesystem::remove_all(folder);
  ASSERT_TRUE(solved);
  for (int k = 0; k < ocp.horizon(); ++k) EXPECT_EQ(here.u[k], elsewhere.u[k]) << k;  // the same solve, bit for bit
}

TEST(Controller, AFailedQpFallsBackToHoverAndThenToTheLastGoodPlan) {
  ControllerConfig config;
  Controller controller(config);
  std::mt19937_64 engine(42);
  RandomCase c = randomCase(engine, controller.horizon());
  SolveInfo info;
  // Good first step.
  controller.step(0.0, c.estimate, c.imu, c.references, info);
  ASSERT_EQ(info.status, SolveStatus::kSolved);
  const InputVector u0 = controller.plan().u[0], u1 = controller.plan().u[1];
  // A NaN in the estimate: the shifted last plan, finite, and said so.
  RelativeState broken = c.estimate;
  broken.p_N_m.x() = std::nan("");
  const Command held = controller.step(0.01, broken, c.imu, c.references, info);
  EXPECT_EQ(info.status, SolveStatus::kInvalidInput);
  EXPECT_TRUE(info.fallback);
  EXPECT_TRUE(held.toVector().allFinite());
  // 10 ms into a 100 ms interval: 10 % of the way from u_0 to u_1 of the last good plan.
  EXPECT_LT((held.toVector() - (0.9 * u0 + 0.1 * u1)).norm(), 1e-12);
  EXPECT_GT((u1 - u0).norm(), 1e-3);  // so that the shift is visible

  // An iteration cap of zero: the QP cannot solve; with no good plan yet, hover.
  ControllerConfig capped = config;
  capped.qp_max_iterations = 0;
  Controller fresh(capped);
  const Command hover = fresh.step(0.0, c.estimate, c.imu, c.references, info);
  EXPECT_EQ(info.status, SolveStatus::kQpFailed);
  EXPECT_TRUE(info.fallback);
  EXPECT_EQ(hover.thrust_mps2, 9.81);
  EXPECT_EQ(hover.rate_B_radps.norm(), 0.0);
  // A NaN in the IMU, and a reference window of the wrong length: finite commands, no throw.
  FrameMotion bad_imu = c.imu;
  bad_imu.rate_N_radps.z() = INFINITY;
  EXPECT_TRUE(fresh.step(0.01, c.estimate, bad_imu, c.references, info).toVector().allFinite());
  EXPECT_EQ(info.status, SolveStatus::kInvalidInput);
  std::vector<StageReference> short_window(3);
  EXPECT_TRUE(fresh.step(0.02, c.estimate, c.imu, short_window, info).toVector().allFinite());
  EXPECT_EQ(info.status, SolveStatus::kInvalidInput);
}

// step() times its preparation (before x0 is needed) and its feedback (from x0 to the
// command) apart, and the two make the step's time: the nanosecond clock's three readings,
// each difference converted once, so the sum matches to the conversions' round-off.
TEST(Controller, AStepTimesItsPreparationAndFeedbackApart) {
  Controller controller(ControllerConfig{});
  std::mt19937_64 engine(44);
  const RandomCase c = randomCase(engine, controller.horizon());
  SolveInfo info;
  for (int i = 0; i < 3; ++i) {
    controller.step(0.01 * i, c.estimate, c.imu, c.references, info);
    ASSERT_EQ(info.status, SolveStatus::kSolved);
    EXPECT_GT(info.preparation_time_us, 0.0) << i;
    EXPECT_GT(info.feedback_time_us, 0.0) << i;
    EXPECT_NEAR(info.preparation_time_us + info.feedback_time_us, info.time_us, 1e-9 * info.time_us) << i;
  }
  // Refused inputs are not prepared: the step is its fallback, all feedback.
  RelativeState broken = c.estimate;
  broken.q_NB.w() = std::nan("");
  controller.step(0.03, broken, c.imu, c.references, info);
  EXPECT_EQ(info.status, SolveStatus::kInvalidInput);
  EXPECT_EQ(info.preparation_time_us, 0.0);
  EXPECT_EQ(info.feedback_time_us, info.time_us);
}

// The solver names come from one table (kSolverKindNames): each builds a controller, and the
// check's error and the config's documentation name every one.
TEST(ControllerConfig, TheSolverNamesAreTheTablesInTheCheckItsErrorAndTheDocs) {
  ControllerConfig config;
  for (const SolverKindName& entry : kSolverKindNames) {
    config.solver = std::string(entry.name);
    EXPECT_NO_THROW(validateConfig(config)) << entry.name;
    EXPECT_EQ(parseSolverKind(entry.name), entry.kind);
  }
  config.solver = "acado";
  std::string message;
  try {
    validateConfig(config);
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "solver: unknown solver 'acado' (known: rti, sqp, ipopt)");
  const std::string yaml = configAsYaml(ControllerConfig{});
  const std::string doc_line = yaml.substr(0, yaml.find('\n'));
  EXPECT_EQ(doc_line, "solver: rti  # rti (one SQP iteration per step), sqp (iterated to convergence) or ipopt");
  for (const SolverKindName& entry : kSolverKindNames) {
    EXPECT_NE(message.find(entry.name), std::string::npos) << entry.name;
    EXPECT_NE(doc_line.find(entry.name), std::string::npos) << entry.name;
  }
}

TEST(Controller, CommandsStayWithinTheBounds) {
  ControllerConfig config;
  Controller controller(config);
  std::mt19937_64 engine(43);
  RandomCase c = randomCase(engine, controller.horizon());
  for (auto& r : c.references) r.p_N_m = {3.0, 3.0, 0.5};  // far away: saturating
  SolveInfo info;
  for (int i = 0; i < 20; ++i) {
    const InputVector u = controller.step(0.01 * i, c.estimate, c.imu, c.references, info).toVector();
    EXPECT_TRUE(((u - config.lowerBound()).array() >= 0.0).all() && ((config.upperBound() - u).array() >= 0.0).all());
  }
}

// Every field has a range; values that would hang a step, overflow or make no sense are
// refused before a controller is built (issue 13: an SQP cap of 2e9 with a tolerance of
// 1e-300 once hung a flight).
TEST(ControllerConfig, RefusesValuesOutsideTheDocumentedRanges) {
  auto refused = [](auto change) {
    ControllerConfig config;
    change(config);
    try {
      validateConfig(config);
    } catch (const InputError&) {
      return true;
    }
    return false;
  };
  EXPECT_FALSE(refused([](ControllerConfig&) {}));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.sqp_max_iterations = 2000000000; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.sqp_tolerance = 1e-300; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.qp_max_iterations = 2000000000; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.step_s = 1e-9, c.horizon_s = 2e-9; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.substeps = 100, c.horizon_s = 4.0; }));  // 40 x 100 > 2000 RK4 steps
  EXPECT_FALSE(refused([](ControllerConfig& c) { c.substeps = 100; }));                       // 20 x 100: the budget
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.weights.position.x() = std::nan(""); }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.weights.velocity.y() = -1.0; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.weights.attitude.z() = 1e308; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.weights.thrust = 0.0; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.thrust_min_mps2 = 12.0, c.thrust_max_mps2 = 11.0; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.thrust_max_mps2 = INFINITY; }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.rate_max_xy_radps = std::nan(""); }));
  EXPECT_TRUE(refused([](ControllerConfig& c) { c.solver = "acado"; }));
}

TEST(ReferenceWindow, FixedPlanInterpolatesWrapsAndHolds) {
  Reference reference;
  reference.sample_step_s = 1.0;
  reference.periodic = true;
  reference.duration_s = 3.0;
  for (int k = 0; k < 3; ++k) {
    ReferenceSample s;
    s.t_s = k;
    s.p_N_m = {static_cast<double>(k), 0.0, 1.0};
    s.q_NB = quaternionFromYawPitchRoll(0.3 * k, 0.0, 0.0);
    reference.samples.push_back(s);
  }
  const FixedPlanWindow periodic(reference);
  EXPECT_NEAR(periodic.at(0.5, false).p_N_m.x(), 0.5, 1e-15);
  EXPECT_LT(rotationAngleBetween(periodic.at(1.5, false).q_NB, quaternionFromYawPitchRoll(0.45, 0.0, 0.0)), 1e-12);
  EXPECT_NEAR(periodic.at(2.5, false).p_N_m.x(), 1.0, 1e-12);  // from the last sample (2) back to the first (0)
  EXPECT_NEAR(periodic.at(3.25, false).p_N_m.x(), 0.25, 1e-12);  // the next lap
  reference.periodic = false;
  reference.duration_s = 2.0;
  const FixedPlanWindow once(reference);
  EXPECT_NEAR(once.at(7.0, false).p_N_m.x(), 2.0, 1e-15);  // holds the last sample
  EXPECT_EQ(once.at(7.0, false).u, Command{}.toVector());  // hover input unless feed-forward
}

}  // namespace
}  // namespace coni::mpc

namespace coni::sim {
namespace {

// Closed-loop bounds. The estimate carries 0.025 m noise per axis, so the paper's e (on the
// estimate) cannot fall below about 0.04 m; the bounds are on the true error, with margins of
// about 2x over what these seeds give, and far below the paper's 0.30 m failure line.
FlightMetrics flyPoint(const std::string& motion, double v, double omega, double seconds) {
  SimulatorConfig config;
  config.motion.type = motion;
  config.motion.speed_mps = v;
  config.motion.yaw_rate_radps = omega;
  FlightOptions options;
  options.duration_s = seconds;
  options.keep_log = false;
  return flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).metrics;
}

TEST(ClosedLoop, HoldsTheFixedPointOverAStillTarget) {
  const FlightMetrics m = flyPoint("still", 0.0, 0.0, 8.0);
  EXPECT_LT(m.mean_true_error_m, 0.02);
  EXPECT_EQ(m.fallbacks, 0);
}

TEST(ClosedLoop, FollowsACirclingTarget) {
  const FlightMetrics m = flyPoint("circle", 1.0, 0.71, 8.0);
  EXPECT_LT(m.mean_true_error_m, 0.04);
  EXPECT_LT(m.max_true_error_m, 0.15);
}

TEST(ClosedLoop, FollowsARollingDeck) {
  const FlightMetrics m = flyPoint("deck", 0.5, 0.3, 8.0);
  EXPECT_LT(m.mean_true_error_m, 0.06);
  EXPECT_LT(m.max_true_error_m, 0.15);
}

TEST(ClosedLoop, LandsWithinFiveCentimetresOfThePad) {
  const auto authored = trajectories::author(
      trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
  SimulatorConfig config;
  config.motion.type = "still";
  FlightOptions options;
  options.duration_s = authored.reference.duration_s + 5.0;
  options.stop_at_touchdown = true;
  options.keep_log = false;
  const FlightMetrics m = flyPaperLoop(config, mpc::FixedPlanWindow(authored.reference), options).metrics;
  EXPECT_TRUE(m.touchdown.reached);
  EXPECT_LT(m.touchdown.position_error_m, 0.05);
  EXPECT_LT(m.touchdown.relative_speed_mps, 0.5);
}

TEST(ClosedLoop, SameSeedSameFlightBitForBit) {
  auto run = [] {
    SimulatorConfig config;
    config.motion.type = "random";
    FlightOptions options;
    options.duration_s = 1.0;
    const FlightResult r = flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options);
    std::vector<double> out;
    for (const auto& row : r.log) out.insert(out.end(), {row.command.thrust_mps2, row.command.rate_B_radps.x(), row.truth.p_N_m.y()});
    return out;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace coni::sim
