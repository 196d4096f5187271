// The relative model: its analytic Jacobians against central differences, the discrete
// map's Jacobians likewise, RK4's order of accuracy, and closed-form special cases.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coni/common/rotation.hpp"
#include "coni/mpc/relative_model.hpp"
#include "support/random_problem.hpp"

namespace coni::mpc {
namespace {

using Problem = test::ModelProblem;
using test::randomProblem;

// Central differences have error O(h^2) f''' + O(eps/h); with h = 1e-6 on values of order 10
// that is about 1e-8 absolute: the tolerance below is 1e-6, far under any real mistake.
constexpr double kStep = 1e-6;
constexpr double kTolerance = 1e-6;

TEST(RelativeModel, ContinuousJacobiansMatchCentralDifferences) {
  std::mt19937_64 engine(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Problem p = randomProblem(engine);
    StateJacobian fx;
    InputJacobian fu;
    relativeDynamicsJacobians(p.x, p.u, p.frame, fx, fu);
    for (int j = 0; j < kStateSize; ++j) {
      StateVector plus = p.x, minus = p.x;
      plus(j) += kStep;
      minus(j) -= kStep;
      const StateVector column = (relativeDynamics(plus, p.u, p.frame) - relativeDynamics(minus, p.u, p.frame)) / (2 * kStep);
      EXPECT_LT((fx.col(j) - column).norm(), kTolerance) << "trial " << trial << " state " << j;
    }
    for (int j = 0; j < kInputSize; ++j) {
      InputVector plus = p.u, minus = p.u;
      plus(j) += kStep;
      minus(j) -= kStep;
      const StateVector column = (relativeDynamics(p.x, plus, p.frame) - relativeDynamics(p.x, minus, p.frame)) / (2 * kStep);
      EXPECT_LT((fu.col(j) - column).norm(), kTolerance) << "trial " << trial << " input " << j;
    }
  }
}

TEST(RelativeModel, DiscreteJacobiansMatchCentralDifferences) {
  std::mt19937_64 engine(12);
  for (int substeps : {1, 3}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Problem p = randomProblem(engine);
      StateJacobian A;
      InputJacobian B;
      const StateVector next = discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A, &B);
      EXPECT_LT((next - discreteStep(p.x, p.u, p.frame, 0.1, substeps)).norm(), 1e-15);  // same map either way
      for (int j = 0; j < kStateSize; ++j) {
        StateVector plus = p.x, minus = p.x;
        plus(j) += kStep;
        minus(j) -= kStep;
        const StateVector column = (discreteStep(plus, p.u, p.frame, 0.1, substeps) -
                                    discreteStep(minus, p.u, p.frame, 0.1, substeps)) / (2 * kStep);
        EXPECT_LT((A.col(j) - column).norm(), kTolerance) << "substeps " << substeps << " state " << j;
      }
      for (int j = 0; j < kInputSize; ++j) {
        InputVector plus = p.u, minus = p.u;
        plus(j) += kStep;
        minus(j) -= kStep;
        const StateVector column = (discreteStep(p.x, plus, p.frame, 0.1, substeps) -
                                    discreteStep(p.x, minus, p.frame, 0.1, substeps)) / (2 * kStep);
        EXPECT_LT((B.col(j) - column).norm(), kTolerance) << "substeps " << substeps << " input " << j;
      }
    }
  }
}

TEST(RelativeModel, Rk4ErrorFallsSixteenfoldWhenTheStepHalves) {
  // Fourth order: the global error scales with h^4. The reference is 256 substeps.
  std::mt19937_64 engine(13);
  const Problem p = randomProblem(engine);
  const StateVector reference = discreteStep(p.x, p.u, p.frame, 0.4, 256);
  const double coarse = (discreteStep(p.x, p.u, p.frame, 0.4, 4) - reference).norm();
  const double fine = (discreteStep(p.x, p.u, p.frame, 0.4, 8) - reference).norm();
  EXPECT_GT(coarse / fine, 13.0);
  EXPECT_LT(coarse / fine, 19.0);
}

TEST(RelativeModel, HoverAboveAStillTargetIsAnEquilibrium) {
  RelativeState state;
  state.p_N_m = {-1.0, 0.0, 2.0};
  const StateVector x_dot = relativeDynamics(state.toVector(), Command{}.toVector(), FrameMotion{});
  EXPECT_LT(x_dot.norm(), 1e-15);
}

TEST(RelativeModel, ABodyAtRestInTheWorldCirclesInARotatingFrame) {
  // Target spinning in place at omega about z, level: a body held still in W at distance r
  // moves in N on a circle, p(t) = Rz(-omega t) p0. It hovers: T = g, and to keep its world
  // attitude its body rate cancels nothing (w = 0) while q_NB turns at -omega.
  const double omega = 0.8;
  FrameMotion frame;
  frame.rate_N_radps = {0.0, 0.0, omega};
  RelativeState state;
  state.p_N_m = {2.0, 0.0, 1.0};
  state.v_N_mps = -frame.rate_N_radps.cross(state.p_N_m);
  StateVector x = state.toVector();
  const double t = 2.0;
  for (int k = 0; k < 200; ++k) x = discreteStep(x, Command{}.toVector(), frame, t / 200, 1);
  const RelativeState end = RelativeState::fromVector(x);
  const Eigen::AngleAxisd back(-omega * t, Eigen::Vector3d::UnitZ());
  EXPECT_LT((end.p_N_m - back * Eigen::Vector3d(2.0, 0.0, 1.0)).norm(), 1e-9);
  EXPECT_LT(rotationAngleBetween(end.q_NB, Eigen::Quaterniond(back)), 1e-9);
}

TEST(RelativeModel, RotorDragActsOnTheVelocityThroughAirAtRestInTheWorld) {
  // Isotropic drag k in a frame spinning at omega about z, no thrust and f = 0 (the target and
  // the body both in free fall): the relative position r_W = R_WN p in W obeys r_W'' = -k r_W',
  // so r_W(t) = r0 + u0 (1 - e^-kt) / k. A body at rest in W (u0 = 0) stays put: the frame's
  // rotation alone makes no drag.
  const double omega = 0.8, k = 0.6, t = 2.0;
  FrameMotion frame;
  frame.specific_force_N_mps2.setZero();
  frame.rate_N_radps = {0.0, 0.0, omega};
  frame.drag_N_per_s = k * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d r0(2.0, 0.0, 1.0);
  for (const Eigen::Vector3d& u0 : {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, -2.0, 0.5)}) {
    RelativeState state;
    state.p_N_m = r0;  // N and W agree at t = 0
    state.v_N_mps = u0 - frame.rate_N_radps.cross(r0);
    StateVector x = state.toVector();
    const InputVector no_thrust(0.0, 0.0, 0.0, 0.0);
    for (int i = 0; i < 400; ++i) x = discreteStep(x, no_thrust, frame, t / 400, 1);
    const Eigen::Vector3d r_W = Eigen::AngleAxisd(omega * t, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(x.head<3>());
    const Eigen::Vector3d expected = r0 + u0 * (1.0 - std::exp(-k * t)) / k;
    EXPECT_LT((r_W - expected).norm(), 1e-9) << u0.transpose();  // RK4 at h = 5 ms: its O(h^4) error is far below
  }
}

TEST(RelativeModel, RotorDragInNIsTheBodyDragTurnedByTheAttitude) {
  // D = R diag(k) R^T: along the body x axis the drag is kx, along body z it is kz.
  const Eigen::Quaterniond q = quaternionFromRotationVector(Eigen::Vector3d(0.3, -0.2, 1.1));
  const Eigen::Vector3d k(0.544, 0.386, 0.1);
  const Eigen::Matrix3d D = rotorDragInN(q, k);
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d body_axis_N = q * Eigen::Vector3d::Unit(axis);
    EXPECT_LT((D * body_axis_N - k(axis) * body_axis_N).norm(), 1e-15);
  }
}

TEST(RelativeModel, FrameAfterAdvancesOmegaByBeta) {
  FrameMotion frame;
  frame.rate_N_radps = {0.1, 0.2, 0.3};
  frame.angular_accel_N_radps2 = {1.0, -1.0, 0.5};
  const FrameMotion later = frameAfter(frame, 0.2);
  EXPECT_LT((later.rate_N_radps - Eigen::Vector3d(0.3, 0.0, 0.4)).norm(), 1e-15);
  EXPECT_EQ(later.specific_force_N_mps2, frame.specific_force_N_mps2);
}

}  // namespace
}  // namespace coni::mpc
