// The Riccati active-set QP solver against a dense KKT solve of the same QP, with bounds
// active; the dense solution's multipliers certify optimality independently, and are the
// truth for the solver's own multipliers, stationarity residual and wrong-signed multiplier.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "coni/common/rotation.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/mpc/riccati_qp.hpp"
#if CONI_TESTS_WITH_SIMULATOR  // the benchmark's QPs come from simulated flights: not in a controller-only build
#include "../bench/saturated_qps.hpp"
#endif
#include "support/sanitizers.hpp"
#include "support/uniform.hpp"

namespace coni::mpc {
namespace {

// A QP as the controller builds it: the Gauss-Newton linearisation of the OCP at a perturbed
// hover trajectory, far from a reference, so that the thrust and rate bounds bite.
QpProblem realisticQp(std::mt19937_64& engine, ControllerConfig config,
                      const Eigen::Vector3d& target = Eigen::Vector3d(1.5, -1.0, 1.0)) {
  std::normal_distribution<double> noise(0.0, 1.0);
  auto uniformState = [&] { return test::uniformMatrix<StateVector>(engine, kStateSize, 1); };
  OptimalControlProblem ocp(config);
  const int N = ocp.horizon();
  FrameMotion frame;
  frame.rate_N_radps = {0.0, 0.0, 0.7};
  frame.specific_force_N_mps2 = {0.2, 0.5, 9.81};
  ocp.setFrame(frame);
  Plan t;
  t.resize(N);
  RelativeState start;
  start.p_N_m = {-1.0, 0.5, 2.0};
  start.q_NB = quaternionFromRotationVector({0.1, -0.2, 0.3});
  t.x[0] = start.toVector();
  for (int k = 0; k < N; ++k) {
    t.u[k] = InputVector(9.81 + 2.0 * noise(engine), 0.5 * noise(engine), 0.5 * noise(engine), 0.5 * noise(engine))
                 .cwiseMax(config.lowerBound()).cwiseMin(config.upperBound());
    t.x[k + 1] = discreteStep(t.x[k], t.u[k], ocp.frame(k), config.step_s, 1) + 0.01 * uniformState();
  }
  std::vector<StageReference> references(N + 1);
  for (auto& r : references) r.p_N_m = target;  // far: large inputs wanted
  QpProblem qp;
  ocp.linearise(t, references, t.x[0] + 0.05 * uniformState(), qp);
  return qp;
}

// The default config with tighter rate and thrust bounds, so that many bounds are active.
ControllerConfig tightBounds(double rate_max_xy_radps, double thrust_max_mps2) {
  ControllerConfig config;
  config.rate_max_xy_radps = rate_max_xy_radps;
  config.thrust_max_mps2 = thrust_max_mps2;
  return config;
}

// A warm start: no bound (cold), or each entry drawn from {-1, 0, +1}: bounds the solution
// leaves, on either side, bounds not active at du = 0.
std::vector<BoundSet> startingSet(std::mt19937_64& engine, int horizon, bool random) {
  std::uniform_int_distribution<int> side(-1, 1);
  std::vector<BoundSet> sets(horizon, BoundSet{0, 0, 0, 0});
  if (random)
    for (BoundSet& set : sets)
      for (auto& a : set) a = static_cast<std::int8_t>(side(engine));
  return sets;
}

struct DenseResult {
  Eigen::VectorXd z, multipliers;  // multipliers: the active bounds' nu, in stage and input order
  Eigen::VectorXd dynamics;        // nu of dx_0 = dx0 and of the N dynamics rows, nx each
  Eigen::MatrixXd H, C;
  Eigen::VectorXd g;
};

// Variables [dx_0..dx_N, du_0..du_N-1]; equalities: dx_0, dynamics, and each active bound.
DenseResult denseKkt(const QpProblem& qp, const std::vector<BoundSet>& active) {
  const int N = qp.horizon(), nx = kStateSize, nu = kInputSize;
  const int n = nx * (N + 1) + nu * N;
  int bounds = 0;
  for (const auto& a : active)
    for (auto v : a) bounds += v != 0;
  const int m = nx * (N + 1) + bounds;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), C = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n), c = Eigen::VectorXd::Zero(m);
  auto xi = [&](int k) { return nx * k; };
  auto ui = [&](int k) { return nx * (N + 1) + nu * k; };
  for (int k = 0; k <= N; ++k) {
    H.block(xi(k), xi(k), nx, nx) = qp.stages[k].Q;
    g.segment(xi(k), nx) = qp.stages[k].q;
    if (k < N) {
      H.block(ui(k), ui(k), nu, nu) = qp.stages[k].R;
      g.segment(ui(k), nu) = qp.stages[k].r;
    }
  }
  C.block(0, 0, nx, nx).setIdentity();
  c.head(nx) = qp.dx0;
  for (int k = 0; k < N; ++k) {
    const int row = nx * (k + 1);
    C.block(row, xi(k + 1), nx, nx).setIdentity();
    C.block(row, xi(k), nx, nx) = -qp.stages[k].A;
    C.block(row, ui(k), nx, nu) = -qp.stages[k].B;
    c.segment(row, nx) = qp.stages[k].d;
  }
  int row = nx * (N + 1);
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < nu; ++j)
      if (active[k][j] != 0) {
        C(row, ui(k) + j) = 1.0;
        c(row++) = active[k][j] < 0 ? qp.stages[k].lower(j) : qp.stages[k].upper(j);
      }
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
  kkt.topLeftCorner(n, n) = H;
  kkt.topRightCorner(n, m) = C.transpose();
  kkt.bottomLeftCorner(m, n) = C;
  Eigen::VectorXd rhs(n + m);
  rhs << -g, c;
  const Eigen::VectorXd solution = kkt.fullPivLu().solve(rhs);
  return {solution.head(n), solution.tail(bounds), solution.segment(n, nx * (N + 1)), H, C, g};
}

// The Riccati solution's variables z and multipliers in the dense KKT's terms: with
// H z + g + C' nu = 0 (denseKkt), nu = -lambda_k on dx_0 = dx0 and on the dynamics into
// stage k, and nu = y on an active bound (QpSolution's L).
struct DenseTerms {
  Eigen::VectorXd z, nu;
};
DenseTerms inDenseTerms(const QpSolution& solution) {
  const int N = static_cast<int>(solution.du.size()), nx = kStateSize, nu = kInputSize;
  DenseTerms t{Eigen::VectorXd(nx * (N + 1) + nu * N), Eigen::VectorXd(nx * (N + 1))};
  for (int k = 0; k <= N; ++k) {
    t.z.segment(nx * k, nx) = solution.dx[k];
    t.nu.segment(nx * k, nx) = -solution.costate[k];
  }
  std::vector<double> bounds;
  for (int k = 0; k < N; ++k) {
    t.z.segment(nx * (N + 1) + nu * k, nu) = solution.du[k];
    for (int j = 0; j < nu; ++j)
      if (solution.active[k][j] != 0) bounds.push_back(solution.bound_multiplier[k](j));
  }
  t.nu.conservativeResize(nx * (N + 1) + static_cast<int>(bounds.size()));
  for (std::size_t i = 0; i < bounds.size(); ++i) t.nu(nx * (N + 1) + static_cast<int>(i)) = bounds[i];
  return t;
}

// The largest wrong-signed multiplier of a working set's bounds (y > 0 at a lower bound or
// y < 0 at an upper one), in the active bounds' order.
double largestWrongSign(const std::vector<BoundSet>& active, const Eigen::VectorXd& bound_multipliers) {
  double worst = 0.0;
  int index = 0;
  for (const BoundSet& set : active)
    for (auto side : set)
      if (side != 0) {
        const double y = bound_multipliers(index++);
        worst = std::max(worst, side < 0 ? y : -y);
      }
  return worst;
}

TEST(RiccatiQp, EqualsTheDenseKktSolutionWithActiveBounds) {
  for (const QpMethod method : {QpMethod::kPrimalDualActiveSet, QpMethod::kPrimalActiveSet}) {
    std::mt19937_64 engine(31);
    ControllerConfig config;
    config.rate_max_xy_radps = 0.6;  // tight, so that many bounds are active
    config.thrust_max_mps2 = 11.0;
    int total_active = 0;
    for (int trial = 0; trial < 5; ++trial) {
      const QpProblem qp = realisticQp(engine, config);
      RiccatiQpSolver solver;
      QpSolution solution;
      solution.resize(qp.horizon());
      const QpSettings settings{.method = method, .max_iterations = 500};
      const QpInfo info = solver.solve(qp, solution, settings);
      ASSERT_EQ(info.status, QpStatus::kSolved);
      const DenseResult dense = denseKkt(qp, solution.active);
      const int N = qp.horizon();
      double scale = 1.0;
      for (int k = 0; k < N; ++k) scale = std::max(scale, solution.du[k].cwiseAbs().maxCoeff());
      for (int k = 0; k <= N; ++k)
        EXPECT_LT((solution.dx[k] - dense.z.segment(kStateSize * k, kStateSize)).cwiseAbs().maxCoeff(), 1e-8 * scale) << k;
      for (int k = 0; k < N; ++k) {
        EXPECT_LT((solution.du[k] - dense.z.segment(kStateSize * (N + 1) + kInputSize * k, kInputSize)).cwiseAbs().maxCoeff(), 1e-8 * scale);
        // Feasible, and the working set's bounds hold exactly.
        EXPECT_TRUE(((solution.du[k] - qp.stages[k].lower).array() >= -1e-12).all());
        EXPECT_TRUE(((qp.stages[k].upper - solution.du[k]).array() >= -1e-12).all());
      }
      // Optimality certificate from the dense solve: with C'nu the multipliers of "du_j = bound",
      // a lower bound needs nu <= 0 (pushing up), an upper bound nu >= 0, in KKT's sign convention
      // H z + g + C' nu = 0.
      int index = 0;
      for (int k = 0; k < N; ++k)
        for (int j = 0; j < kInputSize; ++j) {
          if (solution.active[k][j] == 0) continue;
          const double nu = dense.multipliers(index++);
          if (solution.active[k][j] < 0) EXPECT_LE(nu, 1e-8) << k << " " << j;
          else EXPECT_GE(nu, -1e-8) << k << " " << j;
          ++total_active;
        }
      // The solver's own costates and bound multipliers are the dense KKT's nu, to the 1e-8
      // relative the primal solutions agree to: the dense LU of the whole KKT matrix loses about
      // as many digits in nu as in z. A free input has no multiplier.
      const DenseTerms riccati = inDenseTerms(solution);
      const double nu_scale = std::max(1.0, dense.dynamics.cwiseAbs().maxCoeff());
      EXPECT_LT((riccati.nu.head(dense.dynamics.size()) - dense.dynamics).cwiseAbs().maxCoeff(), 1e-8 * nu_scale) << trial;
      ASSERT_EQ(riccati.nu.size() - dense.dynamics.size(), dense.multipliers.size());
      EXPECT_LT((riccati.nu.tail(dense.multipliers.size()) - dense.multipliers).cwiseAbs().maxCoeff(), 1e-8 * nu_scale) << trial;
      for (int k = 0; k < N; ++k)
        for (int j = 0; j < kInputSize; ++j)
          if (solution.active[k][j] == 0) {
            EXPECT_EQ(solution.bound_multiplier[k](j), 0.0);
          }
      // The stationarity residual is max |H z + g + C' nu| at the Riccati solution, formed
      // densely here: the same quantity summed in another order, so the two agree to round-off
      // of its largest terms (|H z|, |C' nu| up to nu_scale, about 20 terms a row: 1e-16 * 20 *
      // nu_scale, with a margin of 50), and both are that small.
      const Eigen::VectorXd gradient = dense.H * riccati.z + dense.g + dense.C.transpose() * riccati.nu;
      const double dense_residual = gradient.cwiseAbs().maxCoeff(), round_off = 1e-13 * nu_scale;
      EXPECT_NEAR(info.stationarity_residual, dense_residual, round_off) << trial;
      EXPECT_LT(info.stationarity_residual, round_off) << trial;
      // At the optimum no multiplier has the wrong sign: none beyond the method's tolerance,
      // and none beyond the dense solve's accuracy among the dense multipliers.
      EXPECT_LE(info.wrong_sign_multiplier, settings.multiplier_tolerance) << trial;
      EXPECT_LT(largestWrongSign(solution.active, dense.multipliers), 1e-8 * nu_scale) << trial;
    }
    EXPECT_GT(total_active, 10);  // the test did exercise the bounds
  }
}

// Not at the optimum: every input warm-started on its lower bound (du >= 0), where the cost
// wants some inputs higher. One iteration solves the EQP of that working set and finds the
// wrong-signed multipliers; the info reports the largest, equal to the dense KKT's of the
// same working set.
TEST(RiccatiQp, TheLargestWrongSignedMultiplierIsTheDenseKktsOffTheOptimum) {
  std::mt19937_64 engine(35);
  QpProblem qp = realisticQp(engine, ControllerConfig{});
  const int N = qp.horizon();
  for (int k = 0; k < N; ++k) qp.stages[k].lower.setZero();
  RiccatiQpSolver solver;
  QpSolution solution;
  solution.resize(N);
  for (BoundSet& set : solution.active) set = BoundSet{-1, -1, -1, -1};
  const std::vector<BoundSet> start = solution.active;
  const QpInfo info = solver.solve(qp, solution, QpSettings{.max_iterations = 1});
  EXPECT_EQ(info.status, QpStatus::kMaxIterations);
  EXPECT_EQ(info.iterations, 1);
  const DenseResult dense = denseKkt(qp, start);
  const double dense_wrong_sign = largestWrongSign(start, dense.multipliers);
  const double nu_scale = std::max(1.0, dense.dynamics.cwiseAbs().maxCoeff());
  EXPECT_GT(dense_wrong_sign, 1.0);  // the case: far from the optimum
  EXPECT_NEAR(info.wrong_sign_multiplier, dense_wrong_sign, 1e-8 * nu_scale);
  // The point is that EQP's solution: its multipliers are the dense ones (in the start's
  // working set, before the worst one was dropped), its stationarity round-off.
  solution.active = start;
  const DenseTerms riccati = inDenseTerms(solution);
  EXPECT_LT((riccati.nu.tail(dense.multipliers.size()) - dense.multipliers).cwiseAbs().maxCoeff(), 1e-8 * nu_scale);
  EXPECT_LT(info.stationarity_residual, 1e-13 * nu_scale);
}

TEST(RiccatiQp, WithoutActiveBoundsEqualsTheUnconstrainedDenseSolve) {
  std::mt19937_64 engine(32);
  ControllerConfig config;
  config.rate_max_xy_radps = config.rate_max_z_radps = 1e3;
  config.thrust_min_mps2 = 0.0;
  config.thrust_max_mps2 = 1e3;
  const QpProblem qp = realisticQp(engine, config, Eigen::Vector3d(-0.8, 0.4, 2.1));  // near: no bound needed
  RiccatiQpSolver solver;
  QpSolution solution;
  solution.resize(qp.horizon());
  const QpInfo info = solver.solve(qp, solution, QpSettings{.max_iterations = 10});
  ASSERT_EQ(info.status, QpStatus::kSolved);
  for (int k = 0; k < qp.horizon(); ++k)
    for (int j = 0; j < kInputSize; ++j) ASSERT_EQ(solution.active[k][j], 0) << k << " " << j << " " << solution.du[k].transpose();
  EXPECT_EQ(info.iterations, 1);
  EXPECT_EQ(info.riccati_stages, qp.horizon());  // one full recursion
  const DenseResult dense = denseKkt(qp, solution.active);
  for (int k = 0; k < qp.horizon(); ++k)
    EXPECT_LT((solution.du[k] - dense.z.segment(kStateSize * (qp.horizon() + 1) + kInputSize * k, kInputSize)).norm(), 1e-8);
}

TEST(RiccatiQp, AnIterationCapOfZeroReportsMaxIterations) {
  std::mt19937_64 engine(33);
  const QpProblem qp = realisticQp(engine, ControllerConfig{});
  RiccatiQpSolver solver;
  QpSolution solution;
  const QpInfo info = solver.solve(qp, solution, QpSettings{.max_iterations = 0});
  EXPECT_EQ(info.status, QpStatus::kMaxIterations);
  EXPECT_EQ(info.iterations, 0);
  // No EQP was solved: no multipliers, no residual.
  EXPECT_TRUE(std::isnan(info.stationarity_residual));
  EXPECT_TRUE(std::isnan(info.wrong_sign_multiplier));
}

TEST(RiccatiQp, TheResidualIsNotComputedWhenTheSettingsSaySo) {
  std::mt19937_64 engine(36);
  const QpProblem qp = realisticQp(engine, ControllerConfig{});
  RiccatiQpSolver solver;
  QpSolution with, without;
  const QpInfo checked = solver.solve(qp, with);
  const QpInfo unchecked = solver.solve(qp, without, QpSettings{.compute_residual_on_exit = false});
  ASSERT_EQ(checked.status, QpStatus::kSolved);
  EXPECT_TRUE(std::isfinite(checked.stationarity_residual));
  EXPECT_TRUE(std::isnan(unchecked.stationarity_residual));
  EXPECT_EQ(with.du, without.du);  // a check only: the solution is the same
}

// The dense KKT solve of `qp` with the solver's final working set is the optimum if its
// multipliers have their signs and its free inputs keep their bounds; the solver's solution
// must be it. Returns the largest difference in z relative to max(1, |z|): the primal
// solutions of two exact methods, the dense LU's round-off (about 1e-13 here) the larger.
double expectTheDenseOptimum(const QpProblem& qp, const QpSolution& solution, const std::string& what) {
  const DenseResult dense = denseKkt(qp, solution.active);
  const int N = qp.horizon();
  const double scale = std::max(1.0, dense.z.cwiseAbs().maxCoeff());
  const double nu_scale = std::max(1.0, dense.dynamics.cwiseAbs().maxCoeff());
  // The dense solution is the optimum: multipliers in the normal cone (to its round-off),
  // every input within its bounds.
  EXPECT_LT(largestWrongSign(solution.active, dense.multipliers), 1e-9 * nu_scale) << what;
  for (int k = 0; k < N; ++k) {
    const InputVector du = dense.z.segment(kStateSize * (N + 1) + kInputSize * k, kInputSize);
    EXPECT_TRUE(((du - qp.stages[k].lower).array() >= -1e-9 * scale).all()) << what << " stage " << k;
    EXPECT_TRUE(((qp.stages[k].upper - du).array() >= -1e-9 * scale).all()) << what << " stage " << k;
    // The solver's own inputs keep their bounds exactly: fixed ones sit on them, free ones
    // entered the set at any violation.
    EXPECT_TRUE(((solution.du[k] - qp.stages[k].lower).array() >= 0.0).all()) << what << " stage " << k;
    EXPECT_TRUE(((qp.stages[k].upper - solution.du[k]).array() >= 0.0).all()) << what << " stage " << k;
  }
  const DenseTerms riccati = inDenseTerms(solution);
  const double worst = (riccati.z - dense.z).cwiseAbs().maxCoeff() / scale;
  EXPECT_LT(worst, 1e-9) << what;
  EXPECT_LT((riccati.nu - [&] {
              Eigen::VectorXd nu(dense.dynamics.size() + dense.multipliers.size());
              nu << dense.dynamics, dense.multipliers;
              return nu;
            }()).cwiseAbs().maxCoeff(),
            1e-9 * nu_scale)
      << what;
  return worst;
}

int activeCount(const std::vector<BoundSet>& active) {
  int count = 0;
  for (const BoundSet& set : active)
    for (auto side : set) count += side != 0;
  return count;
}

#if CONI_TESTS_WITH_SIMULATOR
// The benchmark's QPs (bench/saturated_qps.hpp): three flights of the controller at the
// thrust and rate bounds. Every QP of each, warm-started as the controller solved it (with
// the controller's settings: no primal fallback) and from a cold start (the wide circle's
// longest cold solve takes 123 iterations: a cap of 500): the primal-dual method solves
// each, to the primal method's solution (the same EQP, 1e-12 relative: both are exact, the
// unique optimum); a sample of them (every 40th, and the one with the most bounds active)
// equals the dense KKT solve to 1e-9. Under the sanitizers, every fourth QP
// (test::caseStride).
TEST(RiccatiQp, SolvesTheSaturatedFlightsQpsAsTheDenseKkt) {
  const std::size_t stride = test::caseStride(4);
  for (const bench::SaturatedSet& set : {bench::largeStepSet(), bench::aggressiveCircleSet(), bench::wideCircleSet()}) {
    const int N = set.qps.front().qp.horizon();
    const std::vector<BoundSet> cold(N, BoundSet{0, 0, 0, 0});
    std::size_t most = 0;
    int most_active = -1, stalls = 0, fallbacks = 0, solves = 0;
    double worst_dense = 0.0, worst_methods = 0.0;
    for (std::size_t i = 0; i < set.qps.size(); i += stride) {
      const QpProblem& qp = set.qps[i].qp;
      for (const bool warm : {true, false}) {
        RiccatiQpSolver solver;
        QpSolution pdas, primal;
        pdas.resize(N);
        primal.resize(N);
        pdas.active = primal.active = warm ? set.qps[i].warm_start : cold;
        const QpInfo info = solver.solve(qp, pdas, warm ? QpSettings{} : QpSettings{.max_iterations = 500});
        ++solves;
        ASSERT_EQ(info.status, QpStatus::kSolved) << set.name << " " << i << (warm ? " warm" : " cold");
        if (warm) {
          EXPECT_EQ(info.primal_iterations, 0) << set.name << " " << i;
        }
        EXPECT_LE(info.wrong_sign_multiplier, QpSettings{}.multiplier_tolerance);
        // The first iteration is a new problem (a full recursion); each later one redoes at
        // most the whole horizon.
        EXPECT_GE(info.riccati_stages, N);
        EXPECT_LE(info.riccati_stages, info.iterations * N);
        stalls += info.least_index_iterations > 0;
        fallbacks += info.primal_iterations > 0;
        ASSERT_EQ(solver.solve(qp, primal, QpSettings{.method = QpMethod::kPrimalActiveSet, .max_iterations = 1000}).status,
                  QpStatus::kSolved);
        double scale = 1.0, difference = 0.0;
        for (int k = 0; k < N; ++k) {
          scale = std::max({scale, primal.du[k].cwiseAbs().maxCoeff(), primal.dx[k + 1].cwiseAbs().maxCoeff()});
          difference = std::max({difference, (pdas.du[k] - primal.du[k]).cwiseAbs().maxCoeff(),
                                 (pdas.dx[k + 1] - primal.dx[k + 1]).cwiseAbs().maxCoeff()});
        }
        worst_methods = std::max(worst_methods, difference / scale);
        if (warm && activeCount(pdas.active) > most_active) most_active = activeCount(pdas.active), most = i;
        if (i % 40 == 0) worst_dense = std::max(worst_dense, expectTheDenseOptimum(qp, pdas, set.name + " " + std::to_string(i)));
      }
    }
    EXPECT_LT(worst_methods, 1e-12) << set.name;
    RiccatiQpSolver solver;
    QpSolution solution;
    solution.resize(N);
    solution.active = set.qps[most].warm_start;
    ASSERT_EQ(solver.solve(set.qps[most].qp, solution).status, QpStatus::kSolved);
    worst_dense = std::max(worst_dense, expectTheDenseOptimum(set.qps[most].qp, solution, set.name + " most"));
    // The sets are what they are for: many QPs hold bounds, some many of them.
    EXPECT_GT(set.saturated, static_cast<int>(set.qps.size()) / 3) << set.name;
    EXPECT_GT(most_active, 20) << set.name;
    std::printf("%s: %d of %zu QPs saturated, at most %d bounds active; %d stalls and %d primal fallbacks in %d "
                "solves; worst relative difference to the dense KKT %.2g, to the primal method %.2g\n",
                set.name.c_str(), set.saturated, set.qps.size(), most_active, stalls, fallbacks, solves, worst_dense,
                worst_methods);
  }
}
#endif

// Random QPs (the realistic linearisations, tight bounds), each from a cold start and from a
// random working set that has little to do with the solution (an infeasible-looking warm
// start: bounds the solution leaves, on either side, bounds not active at du = 0).
TEST(RiccatiQp, EqualsTheDenseKktOnRandomQpsFromAnyWarmStart) {
  std::mt19937_64 engine(41);
  const ControllerConfig config = tightBounds(0.8, 12.0);
  int total_active = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const QpProblem qp = realisticQp(engine, config);
    const int N = qp.horizon();
    for (const bool random_start : {false, true}) {
      RiccatiQpSolver solver;
      QpSolution solution;
      solution.resize(N);
      solution.active = startingSet(engine, N, random_start);
      // A random start can stall the primal-dual update; the least-index rule then finishes
      // (500: as the primal method's test above).
      const QpInfo info = solver.solve(qp, solution, QpSettings{.max_iterations = 500});
      ASSERT_EQ(info.status, QpStatus::kSolved) << trial << " after " << info.iterations << " iterations";
      expectTheDenseOptimum(qp, solution, "trial " + std::to_string(trial) + (random_start ? " random start" : " cold"));
      std::printf("trial %d, %s: %d iterations, %d of them the primal method's\n", trial, random_start ? "random start" : "cold",
                  info.iterations, info.primal_iterations);
      total_active += activeCount(solution.active);
    }
  }
  EXPECT_GT(total_active, 100);
}

// Weakly active bounds: each bound placed exactly at the unconstrained optimum's input (at
// every other stage, the lower bound on the even inputs and the upper on the odd), so that
// the solution is the unconstrained one with those bounds active and zero multipliers. From
// a warm start with all of them, none of them, and the wrong side of each, the method ends
// at that solution without cycling between including and dropping them (no stall).
TEST(RiccatiQp, WeaklyActiveBoundsDoNotMakeItCycle) {
  std::mt19937_64 engine(42);
  ControllerConfig config;
  config.rate_max_xy_radps = config.rate_max_z_radps = 1e3;
  config.thrust_min_mps2 = 0.0;
  config.thrust_max_mps2 = 1e3;
  QpProblem qp = realisticQp(engine, config, Eigen::Vector3d(-0.8, 0.4, 2.1));  // near: no bound needed
  const int N = qp.horizon();
  RiccatiQpSolver solver;
  QpSolution free;
  free.resize(N);
  ASSERT_EQ(solver.solve(qp, free).status, QpStatus::kSolved);
  ASSERT_EQ(activeCount(free.active), 0);
  std::vector<BoundSet> weak(N, BoundSet{0, 0, 0, 0});
  for (int k = 0; k < N; k += 2)
    for (int j = 0; j < kInputSize; ++j) {
      if (j % 2 == 0) qp.stages[k].lower(j) = free.du[k](j), weak[k][j] = -1;
      else qp.stages[k].upper(j) = free.du[k](j), weak[k][j] = +1;
    }
  std::vector<BoundSet> wrong_side = weak;
  for (BoundSet& set : wrong_side)
    for (auto& a : set) a = static_cast<std::int8_t>(-a);
  std::vector<BoundSet> none(N, BoundSet{0, 0, 0, 0});  // not const: the three pointers are of one type
  for (const std::vector<BoundSet>* start : {&weak, &none, &wrong_side}) {
    QpSolution solution;
    solution.resize(N);
    solution.active = *start;
    const QpInfo info = solver.solve(qp, solution);
    ASSERT_EQ(info.status, QpStatus::kSolved);
    // No cycling: the primal-dual update settles by itself (no stall, no fallback); round-off
    // decides which weak bounds end in the set.
    EXPECT_EQ(info.primal_iterations, 0);
    std::printf("weak bounds: %d iterations\n", info.iterations);
    double worst = 0.0;
    for (int k = 0; k < N; ++k) worst = std::max(worst, (solution.du[k] - free.du[k]).cwiseAbs().maxCoeff());
    EXPECT_LT(worst, 1e-9 * std::max(1.0, free.du[0].cwiseAbs().maxCoeff()));
    expectTheDenseOptimum(qp, solution, "weak bounds");
  }
}

// The whole horizon at the bounds: a box of +-0.01 about the linearisation's inputs, far from
// the reference, so that nearly every input of every stage is held by a bound.
TEST(RiccatiQp, SolvesAWholeHorizonAtTheBounds) {
  std::mt19937_64 engine(43);
  QpProblem qp = realisticQp(engine, ControllerConfig{}, Eigen::Vector3d(4.0, -3.0, 0.5));
  const int N = qp.horizon();
  for (int k = 0; k < N; ++k) qp.stages[k].lower.setConstant(-0.01), qp.stages[k].upper.setConstant(0.01);
  int iterations[2] = {0, 0};  // primal-dual, primal
  for (const QpMethod method : {QpMethod::kPrimalDualActiveSet, QpMethod::kPrimalActiveSet}) {
    RiccatiQpSolver solver;
    QpSolution solution;
    solution.resize(N);
    const QpInfo info = solver.solve(qp, solution, QpSettings{.method = method, .max_iterations = 1000});
    ASSERT_EQ(info.status, QpStatus::kSolved);
    EXPECT_GE(activeCount(solution.active), 9 * kInputSize * N / 10);
    expectTheDenseOptimum(qp, solution, method == QpMethod::kPrimalActiveSet ? "primal" : "primal-dual");
    // One bound an iteration for the primal method; the primal-dual method fixes them together.
    iterations[method == QpMethod::kPrimalActiveSet] = info.iterations;
    if (method == QpMethod::kPrimalActiveSet) {
      EXPECT_GE(info.iterations, activeCount(solution.active));
    }
    std::printf("%s: %d iterations (%d primal), %d of %d inputs at a bound\n",
                method == QpMethod::kPrimalActiveSet ? "primal" : "primal-dual", info.iterations, info.primal_iterations,
                activeCount(solution.active), kInputSize * N);
  }
  EXPECT_LT(iterations[0], iterations[1]);
}

// The stall's rule alone: with stall_iterations 0, every iteration after the first EQP
// changes one entry of the working set, the first violation in stage order (Murty's
// least-index rule). It ends at the optimum from a cold start and from a random working
// set, without the primal method, and the info counts its iterations.
TEST(RiccatiQp, TheLeastIndexRuleAloneEndsAtTheOptimum) {
  std::mt19937_64 engine(45);
  for (int trial = 0; trial < 4; ++trial) {
    const QpProblem qp = realisticQp(engine, tightBounds(0.6, 11.0));
    for (const bool random_start : {false, true}) {
      RiccatiQpSolver solver;
      QpSolution solution;
      solution.resize(qp.horizon());
      solution.active = startingSet(engine, qp.horizon(), random_start);
      const QpInfo info =
          solver.solve(qp, solution, QpSettings{.max_iterations = 1000, .stall_iterations = 0, .least_index_iterations = 1000});
      ASSERT_EQ(info.status, QpStatus::kSolved) << trial;
      EXPECT_EQ(info.primal_iterations, 0) << trial;
      EXPECT_EQ(info.least_index_iterations, info.iterations - 1) << trial;
      EXPECT_LE(info.wrong_sign_multiplier, QpSettings{}.multiplier_tolerance);
      expectTheDenseOptimum(qp, solution, "least-index rule, trial " + std::to_string(trial) + (random_start ? " random" : " cold"));
      std::printf("least-index rule, trial %d, %s: %d iterations, %d bounds at the optimum\n", trial,
                  random_start ? "random start" : "cold", info.iterations, activeCount(solution.active));
    }
  }
}

// The last safeguard: with stall_iterations 0 and least_index_iterations 0 the primal method
// takes over after the first EQP, from its solution projected onto the bounds (a feasible
// point that is not du = 0), and still ends at the optimum; the info says how many of the
// iterations were its.
TEST(RiccatiQp, AStallHandsOverToThePrimalMethodFromTheProjectedIterate) {
  std::mt19937_64 engine(44);
  for (int trial = 0; trial < 4; ++trial) {
    const QpProblem qp = realisticQp(engine, tightBounds(0.6, 11.0));
    RiccatiQpSolver solver;
    QpSolution solution;
    solution.resize(qp.horizon());
    const QpInfo info =
        solver.solve(qp, solution, QpSettings{.max_iterations = 500, .stall_iterations = 0, .least_index_iterations = 0});
    ASSERT_EQ(info.status, QpStatus::kSolved) << trial;
    EXPECT_EQ(info.least_index_iterations, 0) << trial;
    EXPECT_GT(info.primal_iterations, 0) << trial;
    EXPECT_EQ(info.iterations, info.primal_iterations + 1) << trial;
    EXPECT_LE(info.wrong_sign_multiplier, QpSettings{}.multiplier_tolerance);
    EXPECT_LT(info.stationarity_residual, 1e-9);
    expectTheDenseOptimum(qp, solution, "after the hand-over, trial " + std::to_string(trial));
  }
}

}  // namespace
}  // namespace coni::mpc
