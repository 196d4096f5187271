// MINCO: the joint-state solve against dense KKT solves (open and closed), continuity (C4 at
// every joint and at a lap's seam), energy against quadrature, every gradient against central
// differences, and the envelope energy gradient against the adjoint one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <unsupported/Eigen/Polynomials>

#include "coni/minco/extrema.hpp"
#include "coni/minco/minco.hpp"
#include "support/uniform.hpp"

namespace coni::minco {
namespace {

struct RandomProblem {
  BoundaryState head, tail;
  Eigen::Matrix3Xd waypoints;
  Eigen::VectorXd durations;
};

RandomProblem randomProblem(int pieces, std::mt19937_64& engine) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0), duration(0.5, 2.0);
  auto vector3 = [&](double scale) -> Eigen::Vector3d { return scale * Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)); };
  RandomProblem p;
  p.head = {vector3(3.0), vector3(1.0), vector3(1.0)};
  p.tail = {vector3(3.0), vector3(1.0), vector3(1.0)};
  p.waypoints.resize(3, pieces - 1);
  for (int i = 0; i < pieces - 1; ++i) p.waypoints.col(i) = vector3(3.0);
  p.durations.resize(pieces);
  for (int i = 0; i < pieces; ++i) p.durations(i) = duration(engine);
  return p;
}

// The minimum-jerk problem as a dense equality-constrained QP, solved by its KKT system:
// min sum_i c_i^T Q(T_i) c_i  s.t. boundary states, waypoints, continuity of p, v, a. Closed
// (periodic): the lap starts at head.position, and the seam is continuous in p, v, a like any
// joint; nothing else is imposed there (its jerk and snap are left to the optimum).
Eigen::MatrixX3d denseKktSolution(const RandomProblem& p, bool periodic = false) {
  const int m = static_cast<int>(p.durations.size()), n = 6 * m, constraints = periodic ? 4 * m : 6 + 4 * (m - 1);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), C = Eigen::MatrixXd::Zero(constraints, n);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(constraints, 3);
  auto row = [](double T, int order) {  // the order-th derivative at T as a row on (c0..c5)
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(6);
    for (int j = order; j < 6; ++j) {
      double factor = 1.0;
      for (int k = 0; k < order; ++k) factor *= j - k;
      r(j) = factor * std::pow(T, j - order);
    }
    return r;
  };
  for (int i = 0; i < m; ++i) {
    const double T = p.durations(i);
    Eigen::Matrix3d Q;  // on (c3, c4, c5): integral of (6 c3 + 24 c4 t + 60 c5 t^2)^2
    Q << 36 * T, 72 * T * T, 120 * std::pow(T, 3),
         72 * T * T, 192 * std::pow(T, 3), 360 * std::pow(T, 4),
         120 * std::pow(T, 3), 360 * std::pow(T, 4), 720 * std::pow(T, 5);
    H.block<3, 3>(6 * i + 3, 6 * i + 3) = 2.0 * Q;
  }
  int r = 0;
  for (int order = 0; order < (periodic ? 1 : 3); ++order, ++r) {
    C.block(r, 0, 1, 6) = row(0.0, order);
    d.row(r) = (order == 0 ? p.head.position : order == 1 ? p.head.velocity : p.head.acceleration).transpose();
  }
  for (int i = 0; i < m - 1; ++i) {
    const double T = p.durations(i);
    C.block(r, 6 * i, 1, 6) = row(T, 0);
    d.row(r++) = p.waypoints.col(i).transpose();
    for (int order = 0; order < 3; ++order, ++r) {
      C.block(r, 6 * i, 1, 6) = row(T, order);
      C.block(r, 6 * i + 6, 1, 6) = -row(0.0, order);
    }
  }
  for (int order = 0; order < 3; ++order, ++r) {
    C.block(r, 6 * (m - 1), 1, 6) = row(p.durations(m - 1), order);
    if (periodic) C.block(r, 0, 1, 6) = -row(0.0, order);  // the seam: back to the start
    else d.row(r) = (order == 0 ? p.tail.position : order == 1 ? p.tail.velocity : p.tail.acceleration).transpose();
  }
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + constraints, n + constraints);
  kkt.topLeftCorner(n, n) = H;
  kkt.topRightCorner(n, constraints) = C.transpose();
  kkt.bottomLeftCorner(constraints, n) = C;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + constraints, 3);
  rhs.bottomRows(constraints) = d;
  return kkt.fullPivLu().solve(rhs).topRows(n);
}

void solveEither(MinimumJerk& minco, const RandomProblem& p, bool periodic) {
  if (periodic) minco.solvePeriodic(p.head.position, p.waypoints, p.durations);
  else minco.solve(p.head, p.tail, p.waypoints, p.durations);
}

TEST(Minco, JointStateSolutionEqualsTheDenseKktSolution) {
  std::mt19937_64 engine(2);
  MinimumJerk minco;  // reused across sizes and kinds, as the planner does
  for (bool periodic : {false, true}) {
    for (int pieces : {1, 2, 3, 5, 10, 25, 50}) {
      if (periodic && pieces < 2) continue;
      const RandomProblem p = randomProblem(pieces, engine);
      solveEither(minco, p, periodic);
      const Eigen::MatrixX3d dense = denseKktSolution(p, periodic);
      // Coefficients are of order 1-100; both solves are backward stable on this system.
      EXPECT_LT((minco.coefficients() - dense).norm(), 1e-8 * (1.0 + dense.norm()))
          << pieces << " pieces" << (periodic ? ", closed" : "");
    }
  }
}

TEST(Minco, ALapIsContinuousThroughSnapAtItsSeamAsAtEveryJoint) {
  // The seam of a closed lap is one more joint: position to snap agree across it to
  // round-off (relative 1e-12 of the values), as at the interior joints.
  std::mt19937_64 engine(8);
  for (int pieces : {2, 3, 7, 18}) {
    const RandomProblem p = randomProblem(pieces, engine);
    MinimumJerk minco;
    minco.solvePeriodic(p.head.position, p.waypoints, p.durations);
    const Trajectory t = minco.trajectory();
    for (int order = 0; order <= 4; ++order) {
      const Eigen::Vector3d end = t.evaluate(t.duration(), order), start = t.evaluate(0.0, order);
      EXPECT_LT((end - start).norm(), 1e-11 * (1.0 + start.norm())) << pieces << " pieces, order " << order;
    }
    EXPECT_LT((t.evaluate(0.0, 0) - p.head.position).norm(), 1e-12);
    // Crackle is where a minimum-jerk joint is free to jump; at the seam as elsewhere.
    for (int i = 0; i + 1 < pieces; ++i)
      for (int order = 0; order <= 4; ++order) {
        const Eigen::Vector3d a = evaluatePiece(t.pieceCoefficients(i), p.durations(i), order),
                              b = evaluatePiece(t.pieceCoefficients(i + 1), 0.0, order);
        EXPECT_LT((a - b).norm(), 1e-11 * (1.0 + a.norm())) << "joint " << i << " order " << order;
      }
  }
}

TEST(Minco, PassesItsWaypointsAndIsFourTimesContinuouslyDifferentiable) {
  std::mt19937_64 engine(3);
  const RandomProblem p = randomProblem(6, engine);
  MinimumJerk minco;
  minco.solve(p.head, p.tail, p.waypoints, p.durations);
  const Trajectory trajectory = minco.trajectory();
  EXPECT_LT((trajectory.evaluate(0.0, 0) - p.head.position).norm(), 1e-12);
  EXPECT_LT((trajectory.evaluate(0.0, 1) - p.head.velocity).norm(), 1e-12);
  EXPECT_LT((trajectory.evaluate(0.0, 2) - p.head.acceleration).norm(), 1e-12);
  EXPECT_LT((trajectory.evaluate(trajectory.duration(), 0) - p.tail.position).norm(), 1e-10);
  EXPECT_LT((trajectory.evaluate(trajectory.duration(), 1) - p.tail.velocity).norm(), 1e-10);
  EXPECT_LT((trajectory.evaluate(trajectory.duration(), 2) - p.tail.acceleration).norm(), 1e-10);
  for (int i = 0; i < 5; ++i) {
    const auto left = trajectory.pieceCoefficients(i), right = trajectory.pieceCoefficients(i + 1);
    const double T = p.durations(i);
    EXPECT_LT((evaluatePiece(left, T, 0) - p.waypoints.col(i)).norm(), 1e-10);
    for (int order = 0; order <= 4; ++order) {  // C^4: position to snap
      const Eigen::Vector3d a = evaluatePiece(left, T, order), b = evaluatePiece(right, 0.0, order);
      EXPECT_LT((a - b).norm(), 1e-9 * (1.0 + a.norm())) << "joint " << i << " order " << order;
    }
  }
}

TEST(Minco, EnergyEqualsTheQuadratureOfSquaredJerk) {
  std::mt19937_64 engine(4);
  const RandomProblem p = randomProblem(4, engine);
  MinimumJerk minco;
  minco.solve(p.head, p.tail, p.waypoints, p.durations);
  // Squared jerk is a degree-4 polynomial per piece: Simpson's rule on 200 panels is exact
  // up to O(h^4) * its fourth derivative; 1e-9 relative is far below any wrong coefficient.
  double quadrature = 0.0;
  const Trajectory trajectory = minco.trajectory();
  for (int i = 0; i < trajectory.pieces(); ++i) {
    const int panels = 200;
    const double h = p.durations(i) / panels;
    for (int k = 0; k < panels; ++k) {
      auto j2 = [&](double tau) { return evaluatePiece(trajectory.pieceCoefficients(i), tau, 3).squaredNorm(); };
      quadrature += h / 6.0 * (j2(k * h) + 4.0 * j2((k + 0.5) * h) + j2((k + 1) * h));
    }
  }
  EXPECT_NEAR(minco.energy(), quadrature, 1e-9 * quadrature);
}

// F(c, T) = energy + sum of W .* c.^2 + w . T: a cost through the coefficients and the durations.
struct TestCost {
  Eigen::MatrixX3d W;
  Eigen::VectorXd w;
  double value(const MinimumJerk& minco, const Eigen::VectorXd& T) const {
    return minco.energy() + (W.array() * minco.coefficients().array().square()).sum() + w.dot(T);
  }
  MinimumJerk::Gradient gradient(const MinimumJerk& minco) const {
    Eigen::MatrixX3d dF_dc = 2.0 * (W.array() * minco.coefficients().array()).matrix();
    Eigen::VectorXd dF_dT = w;
    minco.addEnergyPartials(dF_dc, dF_dT);
    return minco.propagate(dF_dc, dF_dT);
  }
};

TEST(Minco, GradientsAgreeWithCentralDifferences) {
  std::mt19937_64 engine(5);
  for (bool periodic : {false, true})
  for (int pieces : {1, 2, 3, 7}) {
    if (periodic && pieces < 2) continue;
    RandomProblem p = randomProblem(pieces, engine);
    TestCost cost{0.01 * test::uniformMatrix<Eigen::MatrixX3d>(engine, 6 * pieces, 3).cwiseAbs(),
                  test::uniformMatrix<Eigen::VectorXd>(engine, pieces, 1)};
    MinimumJerk minco;
    solveEither(minco, p, periodic);
    const MinimumJerk::Gradient gradient = cost.gradient(minco);
    auto evaluate = [&](const RandomProblem& q) {
      MinimumJerk other;
      solveEither(other, q, periodic);
      return cost.value(other, q.durations);
    };
    // h = 1e-6 on costs of order 1e2-1e3: truncation ~1e-10, round-off ~1e-13 * 1e3 / 1e-6 = 1e-4;
    // so compare relative to the gradient's size, at 1e-5.
    const double h = 1e-6;
    auto check = [&](double analytic, auto perturb, const std::string& what) {
      RandomProblem plus = p, minus = p;
      perturb(plus, h);
      perturb(minus, -h);
      const double numeric = (evaluate(plus) - evaluate(minus)) / (2 * h);
      EXPECT_NEAR(analytic, numeric, 1e-5 * (1.0 + std::abs(numeric))) << what << ", " << pieces << " pieces";
    };
    for (int i = 0; i < pieces; ++i)
      check(gradient.durations(i), [&](RandomProblem& q, double e) { q.durations(i) += e; }, "duration " + std::to_string(i));
    for (int i = 0; i < pieces - 1; ++i)
      for (int axis = 0; axis < 3; ++axis)
        check(gradient.waypoints(axis, i), [&](RandomProblem& q, double e) { q.waypoints(axis, i) += e; }, "waypoint");
    for (int axis = 0; axis < 3; ++axis) {
      check(gradient.head(axis, 0), [&](RandomProblem& q, double e) { q.head.position(axis) += e; },
            periodic ? "seam position" : "head position");
      if (periodic) continue;
      check(gradient.head(axis, 1), [&](RandomProblem& q, double e) { q.head.velocity(axis) += e; }, "head velocity");
      check(gradient.head(axis, 2), [&](RandomProblem& q, double e) { q.head.acceleration(axis) += e; }, "head acceleration");
      check(gradient.tail(axis, 1), [&](RandomProblem& q, double e) { q.tail.velocity(axis) += e; }, "tail velocity");
      check(gradient.tail(axis, 2), [&](RandomProblem& q, double e) { q.tail.acceleration(axis) += e; }, "tail acceleration");
      check(gradient.tail(axis, 0), [&](RandomProblem& q, double e) { q.tail.position(axis) += e; }, "tail position");
    }
  }
}

TEST(Minco, TheEnvelopeEnergyGradientEqualsTheAdjointOne) {
  // energyGradient() skips the adjoint solve because the joint states are optimal for the
  // energy; the full adjoint path from the energy's partials must give the same numbers.
  std::mt19937_64 engine(9);
  for (bool periodic : {false, true})
    for (int pieces : {1, 2, 4, 9}) {
      if (periodic && pieces < 2) continue;
      const RandomProblem p = randomProblem(pieces, engine);
      MinimumJerk minco;
      solveEither(minco, p, periodic);
      Eigen::MatrixX3d dF_dc = Eigen::MatrixX3d::Zero(6 * pieces, 3);
      Eigen::VectorXd dF_dT = Eigen::VectorXd::Zero(pieces);
      minco.addEnergyPartials(dF_dc, dF_dT);
      const MinimumJerk::Gradient adjoint = minco.propagate(dF_dc, dF_dT);
      MinimumJerk::Gradient envelope;
      minco.energyGradient(envelope);
      const double scale = 1.0 + adjoint.durations.norm() + adjoint.waypoints.norm();
      EXPECT_LT((envelope.durations - adjoint.durations).norm(), 1e-10 * scale) << pieces;
      EXPECT_LT((envelope.waypoints - adjoint.waypoints).norm(), 1e-10 * scale) << pieces;
      EXPECT_LT((envelope.head - adjoint.head).norm(), 1e-10 * scale) << pieces;
      EXPECT_LT((envelope.tail - adjoint.tail).norm(), 1e-10 * scale) << pieces;
    }
}

TEST(Extrema, RootBasedMaximaBoundDenseSamplingAndAgreeWithIt) {
  std::mt19937_64 engine(6);
  for (int trial = 0; trial < 10; ++trial) {
    const RandomProblem p = randomProblem(4, engine);
    MinimumJerk minco;
    minco.solve(p.head, p.tail, p.waypoints, p.durations);
    const Trajectory trajectory = minco.trajectory();
    const TrajectoryExtrema extrema = trajectoryExtrema(trajectory);
    double sampled_speed = 0.0, sampled_accel = 0.0, sampled_vertical = 0.0;
    for (double t = 0.0; t <= trajectory.duration(); t += 1e-4) {
      sampled_speed = std::max(sampled_speed, trajectory.evaluate(t, 1).norm());
      sampled_accel = std::max(sampled_accel, trajectory.evaluate(t, 2).norm());
      sampled_vertical = std::max(sampled_vertical, std::abs(trajectory.evaluate(t, 1).z()));
    }
    // The true maximum is at least every sample, and a 1e-4 s grid misses it by O(1e-8) only.
    EXPECT_GE(extrema.speed_mps.value, sampled_speed - 1e-12);
    EXPECT_NEAR(extrema.speed_mps.value, sampled_speed, 1e-5);
    EXPECT_GE(extrema.accel_mps2.value, sampled_accel - 1e-12);
    EXPECT_NEAR(extrema.accel_mps2.value, sampled_accel, 1e-5);
    EXPECT_NEAR(extrema.vertical_speed_mps.value, sampled_vertical, 1e-5);
    EXPECT_NEAR(trajectory.evaluate(extrema.speed_mps.time_s, 1).norm(), extrema.speed_mps.value, 1e-12);
  }
}

TEST(Extrema, PolynomialMaximumAgreesWithCompanionMatrixRootsAndDenseSampling) {
  // The bracketing root finder against the plainer truth (every eigenvalue of the companion
  // matrix as a candidate, Eigen's PolynomialSolver) and a 1e5-point grid, on random
  // polynomials up to degree 12 and on ones with clustered critical points.
  std::mt19937_64 engine(10);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  auto plainMaximum = [](const Eigen::VectorXd& c) {
    auto value = [&](double s) {
      double v = 0.0;
      for (Eigen::Index k = c.size() - 1; k >= 0; --k) v = v * s + c(k);
      return v;
    };
    double best = std::max(value(0.0), value(1.0));
    Eigen::VectorXd d(c.size() - 1);
    for (Eigen::Index k = 1; k < c.size(); ++k) d(k - 1) = k * c(k);
    Eigen::PolynomialSolver<double, Eigen::Dynamic> solver;
    solver.compute(d);
    for (const auto& root : solver.roots())
      if (root.real() >= 0.0 && root.real() <= 1.0) best = std::max(best, value(root.real()));
    return best;
  };
  for (int trial = 0; trial < 300; ++trial) {
    const int degree = 2 + trial % 11;
    Eigen::VectorXd c(degree + 1);
    if (trial % 3 == 0) {  // roots clustered near 0.5: (s - 0.5)^2 (s - 0.5 - e) ... times noise
      Eigen::VectorXd p = Eigen::VectorXd::Ones(1);
      for (int k = 0; k < degree; ++k) {
        const double root = 0.5 + 1e-4 * uniform(engine);
        Eigen::VectorXd q = Eigen::VectorXd::Zero(p.size() + 1);
        q.head(p.size()) -= root * p;
        q.tail(p.size()) += p;
        p = q;
      }
      c = p;
    } else {
      for (int k = 0; k <= degree; ++k) c(k) = uniform(engine) * std::pow(3.0, k % 4);
    }
    const Extremum best = polynomialMaximum(c, 1.0);
    double sampled = -INFINITY;
    for (int i = 0; i <= 100000; ++i) {
      const double s = i * 1e-5;
      double v = 0.0;
      for (int k = degree; k >= 0; --k) v = v * s + c(k);
      sampled = std::max(sampled, v);
    }
    const double scale = c.cwiseAbs().sum();
    EXPECT_GE(best.value, sampled - 1e-14 * scale) << trial;           // never below a sample
    EXPECT_LE(best.value, sampled + 1e-8 * scale) << trial;            // a true value, near the grid's
    EXPECT_NEAR(best.value, plainMaximum(c), 1e-10 * scale) << trial;  // the companion-matrix answer
  }
}

TEST(Extrema, PolynomialMaximumFindsAnInteriorPeak) {
  // -(t - 0.3)^2 (t - 2)^2 + 1 on [0, 2.5]: peaks of 1 at t = 0.3 and t = 2.
  Eigen::VectorXd c(5);
  // (t-0.3)^2 (t-2)^2 = t^4 - 4.6 t^3 + 6.49 t^2 - 2.76 t + 0.36
  c << 1.0 - 0.36, 2.76, -6.49, 4.6, -1.0;
  const Extremum best = polynomialMaximum(c, 2.5);
  EXPECT_NEAR(best.value, 1.0, 1e-12);
  EXPECT_TRUE(std::abs(best.time_s - 0.3) < 1e-6 || std::abs(best.time_s - 2.0) < 1e-6) << best.time_s;
}

}  // namespace
}  // namespace coni::minco
