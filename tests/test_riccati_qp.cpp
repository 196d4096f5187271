// The Riccati active-set QP solver against a dense KKT solve of the same QP, with bounds
// active; the dense solution's multipliers certify optimality independently, and are the
// truth for the solver's own multipliers, stationarity residual and wrong-signed multiplier.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "coni/common/rotation.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/mpc/riccati_qp.hpp"

namespace coni::mpc {
namespace {

// A QP as the controller builds it: the Gauss-Newton linearisation of the OCP at a perturbed
// hover trajectory, far from a reference, so that the thrust and rate bounds bite.
QpProblem realisticQp(std::mt19937_64& engine, ControllerConfig config,
                      const Eigen::Vector3d& target = Eigen::Vector3d(1.5, -1.0, 1.0)) {
  std::normal_distribution<double> noise(0.0, 1.0);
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
    t.x[k + 1] = discreteStep(t.x[k], t.u[k], ocp.frame(k), config.step_s, 1) + 0.01 * StateVector::Random();
  }
  std::vector<StageReference> references(N + 1);
  for (auto& r : references) r.p_N_m = target;  // far: large inputs wanted
  QpProblem qp;
  ocp.linearise(t, references, t.x[0] + 0.05 * StateVector::Random(), qp);
  return qp;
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
    const QpSettings settings{.max_iterations = 500};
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

}  // namespace
}  // namespace coni::mpc
