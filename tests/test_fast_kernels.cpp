// The fast kernels of the control step (RK4 sensitivities from the model's structure, the
// QP build from the cost's structure, the Schur-complement Riccati recursion with its 4 x 4
// Cholesky and the reuse of unchanged stages, each built for AVX2/FMA and for the baseline)
// against the plain dense code they replaced (tests/reference/plain_mpc.cpp): the same
// Jacobians, QPs, QP solutions, plans, commands and costs to 1e-12 relative. Round-off
// differs (other summation orders, FMA); anything beyond 1e-12 is a real difference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "coni/common/rotation.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/kernel_isa.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/trajectories/spec.hpp"
#include "reference/plain_mpc.hpp"
#include "support/random_problem.hpp"

namespace coni::mpc {
namespace {

constexpr double kRelative = 1e-12;

// Runs `body` on each kernel variant this build and CPU have (AVX2/FMA and baseline on
// x86-64), then restores the variant chosen at start.
template <class Body>
void forEachKernelIsa(Body&& body) {
  const KernelIsa chosen = kernelIsa();
  int variants = 0;
  for (KernelIsa isa : {KernelIsa::kBaseline, KernelIsa::kAvx2Fma}) {
    if (!setKernelIsa(isa)) continue;
    SCOPED_TRACE(kernelIsaName(isa));
    body();
    ++variants;
  }
  setKernelIsa(chosen);
  EXPECT_GE(variants, 1);
}

// max |a - b| over max(|b|, 1e-300): the relative difference of two arrays of one quantity.
template <class A, class B>
double relativeDifference(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

// The RK4 state (stage points and next state) is computed term for term as the plain
// reference computes it: bit for bit in the baseline variant; in the AVX2/FMA one a fused
// multiply-add rounds once where the plain code rounds twice, a few units in the last place
// of the state's scale per stage (4 stages, up to 5 substeps: 1e-14 of it bounds them).
// `scale` is the magnitude the compared quantity was computed from (a defect's states).
::testing::AssertionResult expectSameStateImpl(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double scale = 0.0) {
  if (kernelIsa() == KernelIsa::kBaseline) {
    if (a == b) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "baseline: not bit for bit, max |diff| " << (a - b).cwiseAbs().maxCoeff();
  }
  const double bound = 1e-14 * std::max({scale, b.cwiseAbs().maxCoeff(), 1.0});
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max |diff| " << diff << " above " << bound;
}
#define EXPECT_SAME_STATE(...) EXPECT_TRUE(expectSameStateImpl(__VA_ARGS__))

using Problem = test::ModelProblem;
using test::randomProblem;

// The residual written out in scalars gives bit for bit the form through the 4 x 4
// quaternion matrix (the same operations in the same order): every QP is unchanged.
TEST(FastKernels, TheScalarResidualEqualsTheMatrixForm) {
  std::mt19937_64 engine(70);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  int flipped = 0;  // residuals taken the other way round (q_ref^-1 q with a negative w)
  for (int trial = 0; trial < 200; ++trial) {
    const Problem p = randomProblem(engine);
    StageReference reference;
    reference.p_N_m = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    reference.v_N_mps = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
    reference.q_NB = quaternionFromRotationVector(Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)) * 3.0);
    ResidualVector r, r_plain;
    ResidualJacobian J, J_plain;
    stateResidual(p.x, reference, r, &J);
    plain::stateResidual(p.x, reference, r_plain, &J_plain);
    EXPECT_EQ(r, r_plain) << trial;
    EXPECT_EQ(J, J_plain) << trial;
    ResidualVector r_only;
    stateResidual(p.x, reference, r_only, nullptr);
    EXPECT_EQ(r_only, r_plain) << trial;
    flipped += (reference.q_NB.conjugate() * fromWxyz(p.x.segment<4>(6))).w() < 0.0;
  }
  EXPECT_GT(flipped, 20);  // both signs of the shorter way round are compared
  EXPECT_LT(flipped, 180);
}

TEST(FastKernels, Rk4SensitivitiesEqualThePlainDenseOnes) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(71);
    for (int substeps : {1, 2, 5}) {
      for (int trial = 0; trial < 50; ++trial) {
        const Problem p = randomProblem(engine);
        StateJacobian A, A_plain;
        InputJacobian B, B_plain;
        const StateVector next = discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A, &B);
        const StateVector next_plain = plain::discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A_plain, &B_plain);
        EXPECT_SAME_STATE(next, next_plain);
        // Both paths of discreteStep take the same stage points: without Jacobians, the same bits.
        EXPECT_EQ(discreteStep(p.x, p.u, p.frame, 0.1, substeps), next);
        EXPECT_LT(relativeDifference(A, A_plain), kRelative) << substeps << " " << trial;
        EXPECT_LT(relativeDifference(B, B_plain), kRelative) << substeps << " " << trial;
      }
    }
  });
}

// Without B (the estimator's predictStep), the state part leaves out the columns of T and w,
// which evolve on their own: A is bit for bit the A of the full path (the same operations),
// the state too, and so still the plain dense A to round-off. Drag (half the problems) and
// several substeps (which build B's rows all the same) included; the frame part is reused
// or not as it comes.
TEST(FastKernels, Rk4SensitivitiesWithoutBGiveTheFullPathsA) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(74);
    int with_drag = 0;
    for (int substeps : {1, 2, 5}) {
      for (int trial = 0; trial < 50; ++trial) {
        const Problem p = randomProblem(engine);
        with_drag += !p.frame.drag_N_per_s.isZero(0.0);
        StateJacobian A, A_alone, A_plain;
        InputJacobian B, B_plain;
        const StateVector next = discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A, &B);
        const StateVector next_alone = discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A_alone, nullptr);
        plain::discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A_plain, &B_plain);
        EXPECT_EQ(next_alone, next) << substeps << " " << trial;
        EXPECT_EQ(A_alone, A) << substeps << " " << trial;
        EXPECT_LT(relativeDifference(A_alone, A_plain), kRelative) << substeps << " " << trial;
        // B alone, without A: the same B as with it.
        InputJacobian B_alone;
        discreteStep(p.x, p.u, p.frame, 0.1, substeps, nullptr, &B_alone);
        EXPECT_EQ(B_alone, B) << substeps << " " << trial;
      }
    }
    EXPECT_GT(with_drag, 30);  // both kernels, with drag and without, are compared
    EXPECT_LT(with_drag, 120);
  });
}

// The frame part of the sensitivities (the p, v columns, a function of Omega and beta alone)
// is computed once per frame and reused while the frame repeats, as along a horizon with
// Omega held: reused, it still gives the plain dense Jacobians, and exactly what a fresh
// computation gives (after another frame has been asked for in between).
TEST(FastKernels, Rk4SensitivitiesReuseTheFramePartExactly) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(73);
    for (int substeps : {1, 3}) {
      for (bool with_beta : {false, true}) {
        Problem base = randomProblem(engine);
        if (!with_beta) base.frame.angular_accel_N_radps2.setZero();
        StateJacobian A_first;
        InputJacobian B_first;
        discreteStep(base.x, base.u, base.frame, 0.1, substeps, &A_first, &B_first);
        for (int trial = 0; trial < 20; ++trial) {
          Problem p = randomProblem(engine);
          p.frame = base.frame;  // the same frame: the frame part is reused
          StateJacobian A, A_plain;
          InputJacobian B, B_plain;
          discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A, &B);
          plain::discreteStep(p.x, p.u, p.frame, 0.1, substeps, &A_plain, &B_plain);
          EXPECT_LT(relativeDifference(A, A_plain), kRelative) << substeps << " " << trial;
          EXPECT_LT(relativeDifference(B, B_plain), kRelative) << substeps << " " << trial;
        }
        // Another frame in between, then the first problem again: bit for bit the first answer.
        const Problem other = randomProblem(engine);
        StateJacobian A_other, A_again;
        InputJacobian B_other, B_again;
        discreteStep(other.x, other.u, other.frame, 0.1, substeps, &A_other, &B_other);
        discreteStep(base.x, base.u, base.frame, 0.1, substeps, &A_again, &B_again);
        EXPECT_EQ(A_again, A_first);
        EXPECT_EQ(B_again, B_first);
        // A frame that differs from the base's in one entry of the key is a different frame
        // part: its A is the plain reference's, not the cached one.
        auto expectNewFramePart = [&](const Problem& changed, const char* what) {
          StateJacobian A, A_plain;
          InputJacobian B, B_plain;
          discreteStep(changed.x, changed.u, changed.frame, 0.1, substeps, &A, &B);
          plain::discreteStep(changed.x, changed.u, changed.frame, 0.1, substeps, &A_plain, &B_plain);
          EXPECT_LT(relativeDifference(A, A_plain), kRelative) << what;
          EXPECT_GT((A - A_first).cwiseAbs().maxCoeff(), 1e-6) << what;
        };
        Problem turned = base;
        turned.frame.angular_accel_N_radps2.z() += 0.5;
        expectNewFramePart(turned, "beta alone changed (it enters d(v)/d(p))");
        Problem dragged = base;
        dragged.frame.drag_N_per_s(2, 2) += 0.25;
        expectNewFramePart(dragged, "the drag's last entry alone changed (the key's last word; it enters d(v)/d(v))");
      }
    }
  });
}

// sin and cos each in its own function, so that no call site can be made one sincos call.
[[gnu::noinline]] double sinApart(double x) { return std::sin(x); }
[[gnu::noinline]] double cosApart(double x) { return std::cos(x); }

// quaternionFromRotationVector takes sin and cos of the half angle together (one sincos
// call): its quaternion is, bit for bit, the one from the two taken apart, at angles from
// 1e-9 (the Taylor branch) to 4 pi (half angles on both sides of every branch of the
// library's reduction), in every direction.
TEST(FastKernels, TheRotationVectorsQuaternionTakesSinAndCosAsApart) {
  std::mt19937_64 engine(7);
  std::uniform_real_distribution<double> exponent(-9.0, std::log10(4.0 * M_PI));
  std::normal_distribution<double> direction(0.0, 1.0);
  int differing = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    Eigen::Vector3d v(direction(engine), direction(engine), direction(engine));
    v *= std::pow(10.0, exponent(engine)) / v.norm();
    const Eigen::Quaterniond q = quaternionFromRotationVector(v);
    const double angle = v.norm(), half = 0.5 * angle;
    const double scale = angle < 1e-6 ? 0.5 - angle * angle / 48.0 : sinApart(half) / angle;
    const Eigen::Vector3d xyz = scale * v;
    const bool same = q.w() == cosApart(half) && q.x() == xyz.x() && q.y() == xyz.y() && q.z() == xyz.z();
    if (!same && ++differing <= 3) ADD_FAILURE() << "rotation vector " << v.transpose() << ": not bit for bit";
  }
  EXPECT_EQ(differing, 0);
}

// The step's check of its references (one sum of 0 x over all their values, finite only
// when every value is) refuses what each value's allFinite() refused: a NaN or an infinity
// of either sign in any field of any stage; and it takes what that took, a finite value
// however large (1e308, whose sums with its neighbours would overflow).
TEST(FastKernels, TheReferenceCheckRefusesWhatAllFiniteRefused) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ControllerConfig config;
  Controller controller(config);
  const int N = controller.horizon();
  const FixedPointWindow window({-1.0, 0.0, 2.0});
  std::vector<StageReference> good(N + 1);
  window.fill(0.0, config.step_s, false, good);
  RelativeState estimate;
  estimate.p_N_m = {-1.0, 0.1, 1.9};
  const FrameMotion imu;
  // The values of one stage's reference, in the order p, v, q (w x y z), u.
  auto value = [](StageReference& r, int i) -> double& {
    if (i < 3) return r.p_N_m(i);
    if (i < 6) return r.v_N_mps(i - 3);
    if (i < 10) return r.q_NB.coeffs()((i - 6 + 3) % 4);  // Eigen stores x y z w
    return r.u(i - 10);
  };
  SolveInfo info;
  int refused = 0;
  for (int k : {0, 7, N}) {
    for (int i = 0; i < 14; ++i) {
      for (double bad : {std::nan(""), kInf, -kInf}) {
        std::vector<StageReference> references = good;
        value(references[k], i) = bad;
        controller.step(0.01, estimate, imu, references, info);
        EXPECT_EQ(info.status, SolveStatus::kInvalidInput) << k << " " << i << " " << bad;
        refused += info.status == SolveStatus::kInvalidInput;
      }
      std::vector<StageReference> references = good;
      value(references[k], i) = 1e308;
      value(references[k], (i + 1) % 14) = 1e308;
      controller.reset();
      controller.step(0.01, estimate, imu, references, info);
      EXPECT_NE(info.status, SolveStatus::kInvalidInput) << k << " " << i;
      controller.reset();
    }
  }
  EXPECT_EQ(refused, 3 * 14 * 3);
  controller.step(0.02, estimate, imu, good, info);
  EXPECT_EQ(info.status, SolveStatus::kSolved);
}

// A trajectory and references away from each other, the attitude turned, as in a flight.
struct Linearisation {
  Plan t;
  std::vector<StageReference> references;
  StateVector x0;
};

Linearisation randomLinearisation(std::mt19937_64& engine, const OptimalControlProblem& ocp) {
  std::normal_distribution<double> noise(0.0, 1.0);
  const int N = ocp.horizon();
  Linearisation l;
  l.t.resize(N);
  RelativeState start;
  start.p_N_m = {-1.0, 0.5, 2.0};
  start.q_NB = quaternionFromRotationVector({0.1, -0.2, 0.3});
  l.t.x[0] = start.toVector();
  for (int k = 0; k < N; ++k) {
    l.t.u[k] = InputVector(9.81 + 2.0 * noise(engine), 0.5 * noise(engine), 0.5 * noise(engine), 0.5 * noise(engine))
                   .cwiseMax(ocp.config().lowerBound()).cwiseMin(ocp.config().upperBound());
    l.t.x[k + 1] = discreteStep(l.t.x[k], l.t.u[k], ocp.frame(k), ocp.config().step_s, 1);
    for (int i = 0; i < kStateSize; ++i) l.t.x[k + 1](i) += 0.01 * noise(engine);
  }
  l.references.resize(N + 1);
  for (auto& r : l.references) {
    r.p_N_m = Eigen::Vector3d(1.5, -1.0, 1.0) + 0.3 * Eigen::Vector3d(noise(engine), noise(engine), noise(engine));
    r.q_NB = quaternionFromRotationVector({0.3 * noise(engine), 0.3 * noise(engine), 2.0 * noise(engine)});
  }
  l.x0 = l.t.x[0];
  for (int i = 0; i < kStateSize; ++i) l.x0(i) += 0.05 * noise(engine);
  return l;
}

// With `vz_bound`, the soft |v_z| bound at 0.05 m/s: the random trajectories exceed it at
// some nodes and not at others.
OptimalControlProblem tightProblem(int substeps = 1, bool vz_bound = false) {
  ControllerConfig config;
  config.rate_max_xy_radps = 0.6;  // tight, so that many bounds are active
  config.thrust_max_mps2 = 11.0;
  config.substeps = substeps;
  config.weights.terminal_scale = 3.0;
  config.vz_bound = {vz_bound, 0.05, 3000.0};
  OptimalControlProblem ocp(config);
  FrameMotion frame;
  frame.rate_N_radps = {0.05, -0.1, 0.7};
  frame.angular_accel_N_radps2 = {0.0, 0.02, 0.1};
  frame.specific_force_N_mps2 = {0.2, 0.5, 9.81};
  ocp.setFrame(frame);
  return ocp;
}

TEST(FastKernels, TheQpBuildEqualsThePlainDenseOne) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(72);
    for (int substeps : {1, 3}) {
      const OptimalControlProblem ocp = tightProblem(substeps, substeps == 3);
      int bound_nodes = 0;  // nodes where the soft |v_z| bound bites
      for (int trial = 0; trial < 5; ++trial) {
        const Linearisation l = randomLinearisation(engine, ocp);
        QpProblem fast, dense;
        ocp.linearise(l.t, l.references, l.x0, fast);
        plain::linearise(ocp, l.t, l.references, l.x0, dense);
        ASSERT_EQ(fast.stages.size(), dense.stages.size());
        EXPECT_EQ(fast.dx0, dense.dx0);
        for (std::size_t k = 0; k < fast.stages.size(); ++k) {
          const QpStage &f = fast.stages[k], &d = dense.stages[k];
          if (k + 1 < fast.stages.size()) bound_nodes += f.Q(5, 5) > 2.0 * ocp.config().weights.velocity.z() + 1.0;  // W_N is larger
          EXPECT_LT(relativeDifference(f.Q, d.Q), kRelative) << k;
          EXPECT_LT(relativeDifference(f.q, d.q), kRelative) << k;
          if (k + 1 == fast.stages.size()) break;
          EXPECT_LT(relativeDifference(f.A, d.A), kRelative) << k;
          EXPECT_LT(relativeDifference(f.B, d.B), kRelative) << k;
          EXPECT_SAME_STATE(f.d, d.d, l.t.x[k + 1].cwiseAbs().maxCoeff()) << k;
          EXPECT_EQ(f.R, d.R);
          EXPECT_EQ(f.r, d.r);
          EXPECT_EQ(f.lower, d.lower);
          EXPECT_EQ(f.upper, d.upper);
        }
      }
      if (substeps == 3) {
        EXPECT_GT(bound_nodes, 10);  // the bound's terms are compared where they exist
      } else {
        EXPECT_EQ(bound_nodes, 0);
      }
    }
  });
}

// Relative to the largest entry of the whole horizon (entries near zero are compared
// against the quantity's scale, not against themselves).
template <class V>
double horizonDifference(const std::vector<V>& a, const std::vector<V>& b) {
  double scale = 1e-300, worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    scale = std::max(scale, b[k].cwiseAbs().maxCoeff());
    worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff());
  }
  return worst / scale;
}

TEST(FastKernels, TheRiccatiActiveSetSolverEqualsThePlainOne) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(73);
    int total_active = 0, total_iterations = 0;
    const OptimalControlProblem ocp = tightProblem();
    for (int trial = 0; trial < 10; ++trial) {
      const Linearisation l = randomLinearisation(engine, ocp);
      QpProblem qp;
      ocp.linearise(l.t, l.references, l.x0, qp);
      RiccatiQpSolver fast;
      plain::RiccatiQpSolver dense;
      QpSolution a, b;
      a.resize(qp.horizon());
      b.resize(qp.horizon());
      // The plain solver is the primal method: the same iterations, one for one.
      const QpInfo info = fast.solve(qp, a, QpSettings{.method = QpMethod::kPrimalActiveSet, .max_iterations = 500});
      int dense_iterations = 0;
      ASSERT_EQ(info.status, QpStatus::kSolved);
      ASSERT_EQ(dense.solve(qp, b, 500, dense_iterations), QpStatus::kSolved);
      EXPECT_EQ(info.iterations, dense_iterations);
      EXPECT_EQ(a.active, b.active);
      EXPECT_LT(horizonDifference(a.dx, b.dx), kRelative) << trial;
      EXPECT_LT(horizonDifference(a.du, b.du), kRelative) << trial;
      EXPECT_LT(horizonDifference(a.costate, b.costate), kRelative) << trial;
      for (const auto& set : a.active)
        for (auto v : set) total_active += v != 0;
      total_iterations += info.iterations;
    }
    EXPECT_GT(total_active, 50);       // the bounds bite,
    EXPECT_GT(total_iterations, 30);   // and the solver reuses stages over many iterations
  });
}

// Both controllers in one closed loop (the fast one flies, the plain one sees the same
// inputs): every step's command, plan and cost agree to 1e-12 relative.
void compareInClosedLoop(const ReferenceWindow& window, const char* solver, int steps, bool vz_bound = false) {
  sim::SimulatorConfig sim_config;
  sim_config.motion.type = "circle";
  sim_config.motion.speed_mps = 1.0;
  sim_config.motion.yaw_rate_radps = 0.71;
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m + Eigen::Vector3d(1.2, -0.8, 0.6);  // far: the bounds bite
  ControllerConfig config;
  config.solver = solver;
  config.vz_bound = {vz_bound, 0.2, 2000.0};  // the start 0.6 m high descends faster than 0.2 m/s
  sim::Simulator simulator(sim_config);
  Controller fast(config);
  plain::Controller dense(config);
  std::vector<StageReference> references(fast.horizon() + 1);
  double worst_command = 0.0, worst_plan = 0.0, worst_cost = 0.0, worst_step = 0.0;
  int qp_iterations = 0, bound_bites = 0;
  for (int i = 0; i < steps; ++i) {
    const double t = simulator.time_s();
    const RelativeState estimate = simulator.estimatedRelativeState();
    window.fill(t, config.step_s, false, references);
    SolveInfo a, b;
    const Command command = fast.step(t, estimate, simulator.imu().filtered(), references, a);
    const Command plain_command = dense.step(t, estimate, simulator.imu().filtered(), references, b);
    // The QP's solution is unique; its iterations are not (the controller's primal-dual
    // method against the plain primal one), so only the outcomes are compared.
    ASSERT_EQ(a.status, b.status) << i;
    qp_iterations += a.qp_iterations;
    worst_command = std::max(worst_command, relativeDifference(command.toVector(), plain_command.toVector()));
    worst_plan = std::max({worst_plan, horizonDifference(fast.plan().x, dense.plan().x), horizonDifference(fast.plan().u, dense.plan().u)});
    worst_cost = std::max(worst_cost, std::abs(a.cost - b.cost) / b.cost);
    // The step's size (the plan's update four-wide against Eigen's max |dx|, |du|), where it
    // is the whole QP step's (an iterated SQP's last steps are round-off of the plan).
    if (std::string(solver) == "rti") worst_step = std::max(worst_step, std::abs(a.step_norm - b.step_norm) / b.step_norm);
    for (const StateVector& x : fast.plan().x) bound_bites += vz_bound && std::abs(x(5)) > config.vz_bound.max_mps;
    simulator.advance(command, 0.01);
  }
  if (vz_bound) {
    EXPECT_GT(bound_bites, 20);  // plan nodes beyond the bound: its terms are in the comparison
  }
  EXPECT_LT(worst_command, kRelative);
  EXPECT_LT(worst_plan, kRelative);
  EXPECT_LT(worst_cost, kRelative);
  EXPECT_LT(worst_step, kRelative);
  EXPECT_GT(qp_iterations, steps);  // some steps changed the working set
  std::printf("%s: worst relative differences: command %.2g, plan %.2g, cost %.2g, step %.2g; %d QP iterations in %d steps\n",
              kernelIsaName(kernelIsa()), worst_command, worst_plan, worst_cost, worst_step, qp_iterations, steps);
}

// The recursion skips the rows 6-9 of the p, v and T columns of [A B] only when they are
// zero (the relative model's structure); a general QP whose q rows depend on every column
// takes the full products and still equals the plain recursion.
TEST(FastKernels, TheRiccatiSolverWithoutTheModelsStructureEqualsThePlainOne) {
  forEachKernelIsa([&] {
    std::mt19937_64 engine(74);
    std::normal_distribution<double> noise(0.0, 1.0);
    const OptimalControlProblem ocp = tightProblem();
    for (int trial = 0; trial < 5; ++trial) {
      const Linearisation l = randomLinearisation(engine, ocp);
      QpProblem qp;
      ocp.linearise(l.t, l.references, l.x0, qp);
      for (QpStage& s : qp.stages) {  // couple q to p, v and T, a little
        for (int i = 6; i < kStateSize; ++i) {
          for (int c = 0; c < 6; ++c) s.A(i, c) += 0.01 * noise(engine);
          s.B(i, 0) += 0.01 * noise(engine);
        }
      }
      RiccatiQpSolver fast;
      plain::RiccatiQpSolver dense;
      QpSolution a, b;
      a.resize(qp.horizon());
      b.resize(qp.horizon());
      int dense_iterations = 0;
      ASSERT_EQ(fast.solve(qp, a, QpSettings{.method = QpMethod::kPrimalActiveSet, .max_iterations = 500}).status, QpStatus::kSolved);
      ASSERT_EQ(dense.solve(qp, b, 500, dense_iterations), QpStatus::kSolved);
      EXPECT_EQ(a.active, b.active);
      EXPECT_LT(horizonDifference(a.dx, b.dx), kRelative) << trial;
      EXPECT_LT(horizonDifference(a.du, b.du), kRelative) << trial;
      EXPECT_LT(horizonDifference(a.costate, b.costate), kRelative) << trial;
    }
  });
}

TEST(FastKernels, TheControllerFliesTheFixedPointAsThePlainOne) {
  forEachKernelIsa([&] {
    compareInClosedLoop(FixedPointWindow({-1.0, 0.0, 2.0}), "rti", 400);
  });
}

TEST(FastKernels, TheControllerFliesTheLandingAsThePlainOne) {
  forEachKernelIsa([&] {
    const auto authored = trajectories::author(
        trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
    compareInClosedLoop(FixedPlanWindow(authored.reference), "rti", 400);
  });
}

TEST(FastKernels, TheSoftVerticalSpeedBoundFliesAsThePlainOne) {
  forEachKernelIsa([&] {
    compareInClosedLoop(FixedPointWindow({-1.0, 0.0, 2.0}), "rti", 300, true);
  });
}

TEST(FastKernels, TheConvergedSqpEqualsThePlainOne) {
  forEachKernelIsa([&] {
    compareInClosedLoop(FixedPointWindow({-1.0, 0.0, 2.0}), "sqp", 30);
  });
}

}  // namespace
}  // namespace coni::mpc
