// The planner's L-BFGS (minco/src/lbfgs.hpp) against minima known independently: the
// Rosenbrock function's (1, ..., 1) and a convex quadratic's A^-1 b (Eigen's LDLT), with the
// status each way of ending returns, the failures included, and a workspace that carries
// nothing from one call to the next.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "../minco/src/lbfgs.hpp"

namespace coni::minco {
namespace {

// The extended Rosenbrock function: n/2 independent pairs 100 (y - x^2)^2 + (1 - x)^2, each
// with its only minimum 0 at (1, 1).
double rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
  g.setZero(x.size());
  double f = 0.0;
  for (int i = 0; i + 1 < x.size(); i += 2) {
    const double a = x(i + 1) - x(i) * x(i), b = 1.0 - x(i);
    f += 100.0 * a * a + b * b;
    g(i) = -400.0 * a * x(i) - 2.0 * b;
    g(i + 1) = 200.0 * a;
  }
  return f;
}

Eigen::VectorXd classicStart(int n) {  // (-1.2, 1) in every pair
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; i += 2) x(i) = -1.2, x(i + 1) = 1.0;
  return x;
}

// At (1, 1) the Hessian of a pair is [[802, -400], [-400, 200]], whose smaller eigenvalue is
// 0.39936: near the minimum |x - x*| <= |g| / 0.3993.
constexpr double kRosenbrockSmallestCurvature = 0.3993;

// 0.5 x'Ax - b'x + offset with A symmetric positive definite, eigenvalues in [1, 100].
struct Quadratic {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  double offset = 0.0;
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
    g = A * x - b;
    return 0.5 * x.dot(A * x) - b.dot(x) + offset;
  }
};

Quadratic randomQuadratic(int n, unsigned seed) {
  std::mt19937 random(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = normal(random);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
  Eigen::VectorXd eigenvalues = Eigen::VectorXd::LinSpaced(n, 1.0, 100.0);
  Quadratic q;
  q.A = Q * eigenvalues.asDiagonal() * Q.transpose();
  q.A = 0.5 * (q.A + q.A.transpose()).eval();
  q.b.resize(n);
  for (int i = 0; i < n; ++i) q.b(i) = normal(random);
  return q;
}

TEST(Lbfgs, FindsTheRosenbrockMinimumFromTheClassicStart) {
  for (int n : {2, 10}) {
    Eigen::VectorXd x = classicStart(n);
    LbfgsWorkspace workspace;
    const LbfgsSettings settings;
    const LbfgsInfo info = lbfgsMinimise(rosenbrock, x, settings, workspace);
    ASSERT_EQ(info.status, LbfgsStatus::kGradientSmall) << lbfgsStatusMessage(info.status);
    EXPECT_TRUE(lbfgsConverged(info.status));
    // |g|_inf <= 1e-6 (f is near 0, so the tolerance is absolute): |x - x*|_2 is at most
    // sqrt(n) 1e-6 / 0.3993, 7.9e-6 for n = 10.
    const double bound = std::sqrt(n) * settings.gradient_tolerance / kRosenbrockSmallestCurvature;
    EXPECT_LE((x - Eigen::VectorXd::Ones(n)).norm(), bound) << "n = " << n;
    Eigen::VectorXd g;
    EXPECT_EQ(info.cost, rosenbrock(x, g));  // the cost reported is the returned point's
    EXPECT_LE(g.lpNorm<Eigen::Infinity>(), settings.gradient_tolerance);
    EXPECT_GT(info.iterations, 10);  // the valley takes many steps: the run really iterated
  }
}

TEST(Lbfgs, FindsTheClosedFormMinimiserOfAConvexQuadratic) {
  const int n = 20;
  const Quadratic q = randomQuadratic(n, 7);
  const Eigen::VectorXd x_star = q.A.ldlt().solve(q.b);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), g;
  LbfgsWorkspace workspace;
  const LbfgsSettings settings;
  const LbfgsInfo info = lbfgsMinimise(q, x, settings, workspace);
  ASSERT_EQ(info.status, LbfgsStatus::kGradientSmall) << lbfgsStatusMessage(info.status);
  // |A (x - x*)| = |g| <= sqrt(n) |g|_inf and the smallest eigenvalue is 1.
  const double f_star = q(x_star, g);
  EXPECT_LE((x - x_star).norm(), std::sqrt(n) * settings.gradient_tolerance * std::max(1.0, std::abs(info.cost)));
  EXPECT_NEAR(info.cost, f_star, 1e-10 * std::max(1.0, std::abs(f_star)));
}

TEST(Lbfgs, AWorkspaceCarriesNothingFromOneCallToTheNext) {
  const Quadratic q = randomQuadratic(20, 3);
  Eigen::VectorXd fresh = Eigen::VectorXd::Zero(20);
  LbfgsWorkspace fresh_workspace;
  const LbfgsInfo first = lbfgsMinimise(q, fresh, LbfgsSettings{}, fresh_workspace);
  // The same problem after another of a different size in the same workspace: bit for bit.
  LbfgsWorkspace reused;
  Eigen::VectorXd other = classicStart(2);
  lbfgsMinimise(rosenbrock, other, LbfgsSettings{}, reused);
  Eigen::VectorXd again = Eigen::VectorXd::Zero(20);
  const LbfgsInfo second = lbfgsMinimise(q, again, LbfgsSettings{}, reused);
  EXPECT_EQ(first.iterations, second.iterations);
  EXPECT_EQ(first.cost, second.cost);
  EXPECT_TRUE(fresh == again);
}

TEST(Lbfgs, TheProgressIsToldEveryIterationInOrder) {
  Eigen::VectorXd x = classicStart(2);
  LbfgsWorkspace workspace;
  std::vector<int> told;
  const LbfgsInfo info = lbfgsMinimise(rosenbrock, x, LbfgsSettings{}, workspace, [&](int k) { told.push_back(k); });
  ASSERT_EQ(static_cast<int>(told.size()), info.iterations);
  for (int k = 0; k < info.iterations; ++k) EXPECT_EQ(told[k], k + 1);
}

TEST(Lbfgs, StopsAtTheIterationLimitWithTheIterateSoFar) {
  Eigen::VectorXd x = classicStart(2), g;
  const double f_start = rosenbrock(x, g);
  LbfgsWorkspace workspace;
  LbfgsSettings settings;
  settings.max_iterations = 3;
  const LbfgsInfo info = lbfgsMinimise(rosenbrock, x, settings, workspace);
  EXPECT_EQ(info.status, LbfgsStatus::kIterationLimit);
  EXPECT_FALSE(lbfgsConverged(info.status));
  EXPECT_STREQ(lbfgsStatusMessage(info.status), "iteration limit reached");
  EXPECT_EQ(info.iterations, 3);
  EXPECT_LT(info.cost, f_start);  // every step decreases the cost
  EXPECT_EQ(info.cost, rosenbrock(x, g));
}

TEST(Lbfgs, AStartWhoseCostIsNotFiniteIsRefusedAndLeftAlone) {
  const Eigen::VectorXd start = classicStart(2);
  Eigen::VectorXd x = start;
  LbfgsWorkspace workspace;
  const auto nan = [](const Eigen::VectorXd& v, Eigen::VectorXd& g) {
    g.setZero(v.size());
    return std::nan("");
  };
  const LbfgsInfo info = lbfgsMinimise(nan, x, LbfgsSettings{}, workspace);
  EXPECT_EQ(info.status, LbfgsStatus::kStartNotFinite);
  EXPECT_FALSE(lbfgsConverged(info.status));
  EXPECT_STREQ(lbfgsStatusMessage(info.status), "the starting point's cost is not finite");
  EXPECT_EQ(info.iterations, 0);
  EXPECT_TRUE(x == start);
}

// |x|^2 with its gradient's sign flipped (a wrong gradient): no step along -g decreases the
// cost, so the line search fails; converged at round-off only if the gradient was small.
double wrongGradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
  g = -2.0 * x;
  return x.squaredNorm();
}

TEST(Lbfgs, AWrongGradientFailsTheLineSearchUnlessItIsAtRoundOff) {
  LbfgsWorkspace workspace;
  const LbfgsSettings settings;
  Eigen::VectorXd x = Eigen::Vector2d(1.0, 1.0);
  LbfgsInfo info = lbfgsMinimise(wrongGradient, x, settings, workspace);
  EXPECT_EQ(info.status, LbfgsStatus::kLineSearchFailed);
  EXPECT_FALSE(lbfgsConverged(info.status));
  EXPECT_STREQ(lbfgsStatusMessage(info.status), "the line search found no descent");
  EXPECT_EQ(info.iterations, 0);
  EXPECT_TRUE(x == Eigen::Vector2d(1.0, 1.0));
  // |g|_inf = 2e-4: within round_off_gradient (1e-3), outside gradient_tolerance (1e-6).
  x = Eigen::Vector2d(1e-4, 0.0);
  info = lbfgsMinimise(wrongGradient, x, settings, workspace);
  EXPECT_EQ(info.status, LbfgsStatus::kNoDescentAtRoundOff);
  EXPECT_TRUE(lbfgsConverged(info.status));
  EXPECT_STREQ(lbfgsStatusMessage(info.status), "no further descent at round-off (gradient small)");
}

TEST(Lbfgs, AStalledCostWithASmallGradientIsStationary) {
  // The gradient test off (a gradient is never exactly 0 here) and a loose stall test: the
  // run ends by the stall, near the minimiser, as the gradient condition demands.
  const int n = 20;
  Quadratic q = randomQuadratic(n, 11);
  q.offset = 1e3;
  const Eigen::VectorXd x_star = q.A.ldlt().solve(q.b);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), g;
  LbfgsWorkspace workspace;
  LbfgsSettings settings;
  settings.gradient_tolerance = 0.0;
  settings.stationary_change = 1e-9;
  const LbfgsInfo info = lbfgsMinimise(q, x, settings, workspace);
  ASSERT_EQ(info.status, LbfgsStatus::kCostStationary) << lbfgsStatusMessage(info.status);
  EXPECT_TRUE(lbfgsConverged(info.status));
  EXPECT_STREQ(lbfgsStatusMessage(info.status), "cost stationary to round-off");
  EXPECT_GE(info.iterations, settings.stationary_window + 1);  // a full window of costs was compared
  // |g|_inf <= 1e-4 |f| at the stop, the smallest eigenvalue is 1: |x - x*| <= sqrt(n) 1e-4 |f|.
  q(x, g);
  EXPECT_LE(g.lpNorm<Eigen::Infinity>(), settings.stationary_gradient * std::abs(info.cost));
  EXPECT_LE((x - x_star).norm(), std::sqrt(n) * settings.stationary_gradient * std::abs(info.cost));
}

}  // namespace
}  // namespace coni::minco
