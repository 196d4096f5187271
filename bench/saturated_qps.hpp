#pragma once
// The saturated QP sets of the tight-bounds benchmark and its instruction-count workload
// (docs/performance.md, "Tight bounds"): every QP that mpc::Controller (rti, the default
// config) solves in a closed-loop flight at the thrust and rate bounds, with the working
// set it was warm-started from. The controller keeps its QP to itself, so each one is
// formed again here as the controller forms it (the plan shifted to the step's time, the
// linearisation, the initial deviation) and checked to be the controller's: its solution
// added to the linearisation point must be the controller's new plan to 1e-9. The flights
// are deterministic (the simulator's noise is seeded).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "coni/mpc/controller.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/mpc/riccati_qp.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::bench {

struct CapturedQp {
  mpc::QpProblem qp;
  std::vector<mpc::BoundSet> warm_start;  // the controller's working set before the solve
};

struct SaturatedSet {
  std::string name;
  std::vector<CapturedQp> qps;
  std::vector<mpc::Command> commands;  // the controller's command at each step
  int saturated = 0;                   // QPs with a bound active at the solution
};

// How much the controller's answer changes from one control step to the next and to the one
// after: a real-time iteration that oscillates at the bounds (a period of two steps) changes
// more to the next step than to the one after. Means over the steps of a set.
struct StepChanges {
  double set_next = 0.0, set_after = 0.0;               // working-set entries that differ
  double rate_next_radps = 0.0, rate_after_radps = 0.0;  // |the rate command's change|
};

inline StepChanges stepChanges(const SaturatedSet& set) {
  StepChanges c;
  // QP i's warm start is the solution's working set of step i - 1.
  auto differ = [&](std::size_t i, std::size_t j) {
    int d = 0;
    for (std::size_t k = 0; k < set.qps[i].warm_start.size(); ++k)
      for (int r = 0; r < 4; ++r) d += set.qps[i].warm_start[k][r] != set.qps[j].warm_start[k][r];
    return static_cast<double>(d);
  };
  int n = 0;
  for (std::size_t i = 1; i + 2 < set.qps.size(); ++i, ++n) {
    c.set_next += differ(i, i + 1);
    c.set_after += differ(i, i + 2);
    c.rate_next_radps += (set.commands[i + 1].rate_B_radps - set.commands[i].rate_B_radps).norm();
    c.rate_after_radps += (set.commands[i + 2].rate_B_radps - set.commands[i].rate_B_radps).norm();
  }
  if (n == 0) return c;
  c.set_next /= n, c.set_after /= n, c.rate_next_radps /= n, c.rate_after_radps /= n;
  return c;
}

// A reference circle in N about (-1, 0, 2) at 2 m height, level, hover input (the paper's
// reference inputs). The sets' two are beyond the vehicle: radius 2 m at 3 rad/s (18 m/s^2
// towards its centre, which with gravity needs T = 20.5 > 20 m/s^2), and radius 3 m at
// 2 rad/s (12 m/s^2, to which the target's own turn adds its Coriolis term).
class ReferenceCircle final : public mpc::ReferenceWindow {
 public:
  ReferenceCircle(double radius_m, double rate_radps) : radius_m_(radius_m), rate_radps_(rate_radps) {}
  void fill(double t_s, double step_s, bool feedforward, std::vector<mpc::StageReference>& out) const override {
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = at(t_s + static_cast<double>(k) * step_s, feedforward);
  }
  mpc::StageReference at(double t_s, bool) const override {
    mpc::StageReference r;
    const double angle = rate_radps_ * t_s;
    r.p_N_m = Eigen::Vector3d(-1.0 + radius_m_ * (std::cos(angle) - 1.0), radius_m_ * std::sin(angle), 2.0);
    r.v_N_mps = radius_m_ * rate_radps_ * Eigen::Vector3d(-std::sin(angle), std::cos(angle), 0.0);
    return r;
  }

 private:
  double radius_m_, rate_radps_;
};

namespace detail {

inline void normaliseAttitude(mpc::StateVector& x) {
  const double norm = x.segment<4>(6).norm();
  if (norm > 0.0) x.segment<4>(6) /= norm;
}

// Controller::shift: the plan moved on by elapsed / step of a shooting interval.
inline void shift(const mpc::OptimalControlProblem& ocp, mpc::Plan& plan, double elapsed_s) {
  const mpc::ControllerConfig& c = ocp.config();
  const int N = ocp.horizon();
  double remaining = std::max(0.0, elapsed_s) / c.step_s;
  while (remaining > 1e-12) {
    const double s = std::min(1.0, remaining);
    remaining -= s;
    const mpc::StateVector beyond = mpc::discreteStep(plan.x[N], plan.u[N - 1], ocp.frame(N), c.step_s, c.substeps);
    for (int k = 0; k < N; ++k) {
      plan.x[k] = (1.0 - s) * plan.x[k] + s * plan.x[k + 1];
      if (k + 1 < N) plan.u[k] = (1.0 - s) * plan.u[k] + s * plan.u[k + 1];
    }
    plan.x[N] = (1.0 - s) * plan.x[N] + s * beyond;
  }
  for (auto& x : plan.x) normaliseAttitude(x);
}

}  // namespace detail

// Flies `steps` control steps (100 Hz) of the paper's circling target from `start_N_m`
// towards `window`, keeping every QP the controller solved. Throws std::logic_error if a
// QP formed here is not the controller's, or a step did not solve.
inline SaturatedSet captureFlight(const std::string& name, const mpc::ReferenceWindow& window, const Eigen::Vector3d& start_N_m,
                                  int steps) {
  sim::SimulatorConfig sim_config;
  sim_config.motion.type = "circle";
  sim_config.motion.speed_mps = 1.0;
  sim_config.motion.yaw_rate_radps = 0.71;
  sim_config.initial_position_N_m = start_N_m;
  sim::Simulator simulator(sim_config);
  const mpc::ControllerConfig config;
  mpc::Controller controller(config);
  mpc::OptimalControlProblem ocp(config);
  const int N = ocp.horizon();
  std::vector<mpc::StageReference> references(N + 1);
  mpc::RiccatiQpSolver solver(N);
  mpc::QpSolution solution;
  solution.resize(N);
  mpc::Plan plan;
  double plan_time_s = 0.0;
  SaturatedSet set{name, {}, {}, 0};
  set.qps.reserve(steps);
  set.commands.reserve(steps);
  for (int i = 0; i < steps; ++i) {
    const double t = simulator.time_s();
    const mpc::RelativeState estimate = simulator.estimatedRelativeState();
    const mpc::FrameMotion imu = simulator.imu().filtered();
    window.fill(t, config.step_s, config.feedforward, references);
    // The QP as the controller forms it: from its last plan shifted to now, or (the first
    // step) from the references' inputs rolled out from the estimate.
    const mpc::StateVector x0 = estimate.toVector();
    ocp.setFrame(imu);
    if (i == 0) {
      plan.resize(N);
      plan.x[0] = x0;
      for (int k = 0; k < N; ++k) {
        plan.u[k] = references[k].u.cwiseMax(config.lowerBound()).cwiseMin(config.upperBound());
        plan.x[k + 1] = mpc::discreteStep(plan.x[k], plan.u[k], ocp.frame(k), config.step_s, config.substeps);
      }
    } else {
      plan = controller.plan();
      detail::shift(ocp, plan, t - plan_time_s);
    }
    plan_time_s = t;
    CapturedQp captured;
    ocp.linearise(plan, references, plan.x[0], captured.qp);
    captured.qp.dx0 = x0 - plan.x[0];
    captured.warm_start = solution.active;
    mpc::SolveInfo info;
    const mpc::Command command = controller.step(t, estimate, imu, references, info);
    if (info.status != mpc::SolveStatus::kSolved || info.fallback)
      throw std::logic_error(name + ": step " + std::to_string(i) + " did not solve (" + mpc::solveStatusName(info.status) + ")");
    mpc::QpSettings settings;
    settings.compute_residual_on_exit = false;
    if (solver.solve(captured.qp, solution, settings).status != mpc::QpStatus::kSolved)
      throw std::logic_error(name + ": step " + std::to_string(i) + ": the QP formed here did not solve");
    double worst = 0.0;
    for (int k = 0; k < N; ++k) {
      const mpc::InputVector u = (plan.u[k] + solution.du[k]).cwiseMax(config.lowerBound()).cwiseMin(config.upperBound());
      worst = std::max({worst, (u - controller.plan().u[k]).cwiseAbs().maxCoeff(),
                        (plan.x[k + 1] + solution.dx[k + 1] - controller.plan().x[k + 1]).cwiseAbs().maxCoeff()});
    }
    if (!(worst < 1e-9))
      throw std::logic_error(name + ": step " + std::to_string(i) + ": the QP formed here is not the controller's (" +
                             std::to_string(worst) + ")");
    bool any = false;
    for (const mpc::BoundSet& a : solution.active)
      for (auto side : a) any = any || side != 0;
    set.saturated += any;
    set.qps.push_back(std::move(captured));
    set.commands.push_back(command);
    simulator.advance(command, 0.01);
  }
  return set;
}

// The three flights: a 5.2 m step to the paper's fixed point (from 4 m behind, 3 m to the
// right and 1.5 m above it), the aggressive circle and the wide one; 4 s each (400 QPs).
inline SaturatedSet largeStepSet(int steps = 400) {
  return captureFlight("large_step", mpc::FixedPointWindow({-1.0, 0.0, 2.0}), Eigen::Vector3d(3.0, -3.0, 3.5), steps);
}
inline SaturatedSet aggressiveCircleSet(int steps = 400) {
  const ReferenceCircle window(2.0, 3.0);
  return captureFlight("aggressive_circle", window, window.at(0.0, false).p_N_m, steps);
}
inline SaturatedSet wideCircleSet(int steps = 400) {
  const ReferenceCircle window(3.0, 2.0);
  return captureFlight("wide_circle", window, window.at(0.0, false).p_N_m, steps);
}

// The QP with its bounds removed: the unconstrained solve of the same data.
inline mpc::QpProblem withoutBounds(mpc::QpProblem qp) {
  for (mpc::QpStage& s : qp.stages) {
    s.lower.setConstant(-mpc::kQpInfinity);
    s.upper.setConstant(mpc::kQpInfinity);
  }
  return qp;
}

}  // namespace coni::bench
