// The Riccati active-set QP solver against a dense KKT solve of the same QP, with bounds
// active; the dense solution's multipliers certify optimality independently.
#include <gtest/gtest.h>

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
  Trajectory t;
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
  Eigen::VectorXd z, multipliers;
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
  return {solution.head(n), solution.tail(bounds)};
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
    ASSERT_EQ(solver.solve(qp, solution, QpSettings{.max_iterations = 500}).status, QpStatus::kSolved);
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
  }
  EXPECT_GT(total_active, 10);  // the test did exercise the bounds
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
  EXPECT_EQ(solver.solve(qp, solution, QpSettings{.max_iterations = 0}).status, QpStatus::kMaxIterations);
}

}  // namespace
}  // namespace coni::mpc
