// Speed of the controller (docs/performance.md): one real-time step (preparation and
// feedback) in closed loop on the fixed-point and landing problems, CPU time per step with
// median and p99 against the goals (15 and 30 us); one converged SQP solve and one Ipopt
// solve of the same NLP; and one whole 20 s fixed-point flight in-process (goal 50 ms).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

#include "coni/mpc/controller.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/trajectories/spec.hpp"
#include "reference/plain_mpc.hpp"
#include "step_timer.hpp"

namespace {

using namespace coni;

sim::SimulatorConfig circlingTarget() {
  sim::SimulatorConfig config;
  config.motion.type = "circle";
  config.motion.speed_mps = 1.0;
  config.motion.yaw_rate_radps = 0.71;
  return config;
}

template <class ControllerType = mpc::Controller>
void runClosedLoop(benchmark::State& state, const mpc::ReferenceWindow& window, const char* solver, bool with_goals = true) {
  sim::SimulatorConfig sim_config = circlingTarget();
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m;
  mpc::ControllerConfig config;
  config.solver = solver;
  sim::Simulator simulator(sim_config);
  ControllerType controller(config);
  std::vector<mpc::StageReference> references(controller.horizon() + 1);
  bench::StepTimer timer;
  mpc::SolveInfo info;
  for (auto _ : state) {
    const double t = simulator.time_s();
    const mpc::RelativeState estimate = simulator.estimatedRelativeState();
    window.fill(t, config.step_s, false, references);
    timer.start();
    const mpc::Command command = controller.step(t, estimate, simulator.imu().filtered(), references, info);
    timer.stop(state);
    simulator.advance(command, 0.01);
    if (t > 6.0) {  // keep every run within the reference: start the flight again
      simulator = sim::Simulator(sim_config);
      controller = ControllerType(config);
    }
  }
  timer.report(state, with_goals ? 15.0 : 0.0, with_goals ? 30.0 : 0.0);
}

void BM_RtiStepFixedPoint(benchmark::State& state) {
  runClosedLoop(state, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), "rti");
}
BENCHMARK(BM_RtiStepFixedPoint)->Name("Controller/rti_step/fixed_point")->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

void BM_RtiStepLanding(benchmark::State& state) {
  static const auto authored = trajectories::author(
      trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
  runClosedLoop(state, mpc::FixedPlanWindow(authored.reference), "rti");
}
BENCHMARK(BM_RtiStepLanding)->Name("Controller/rti_step/landing")->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

// The same with the plain dense kernels the fast ones replaced (tests/reference/plain_mpc.cpp):
// the before of docs/performance.md, measured beside the after under the same load.
void BM_RtiStepFixedPointPlain(benchmark::State& state) {
  runClosedLoop<mpc::plain::Controller>(state, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), "rti", false);
}
BENCHMARK(BM_RtiStepFixedPointPlain)->Name("Controller/rti_step/fixed_point/plain_kernels")->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

// The QP solve alone (the Riccati recursion and the forward pass: no bound becomes active)
// on the fixed-point QP of a hover plan over the circling target: the step's largest part,
// repeatable (the same QP every iteration).
void BM_RiccatiQpSolve(benchmark::State& state) {
  mpc::ControllerConfig config;
  mpc::OptimalControlProblem ocp(config);
  const int N = ocp.horizon();
  mpc::FrameMotion imu;
  imu.rate_N_radps = {0.0, 0.0, 0.71};
  imu.specific_force_N_mps2 = {0.0, 0.71, 9.81};
  ocp.setFrame(imu);
  mpc::RelativeState start;
  start.p_N_m = {-1.5, 0.4, 1.6};
  start.v_N_mps = {0.3, -0.2, 0.0};
  start.q_NB = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 3).normalized()));
  mpc::Plan plan;
  plan.resize(N);
  plan.x[0] = start.toVector();
  for (int k = 0; k < N; ++k) {
    plan.u[k] = mpc::Command{}.toVector();
    plan.x[k + 1] = mpc::discreteStep(plan.x[k], plan.u[k], ocp.frame(k), config.step_s, config.substeps);
  }
  std::vector<mpc::StageReference> references(N + 1);
  for (auto& r : references) r.p_N_m = {-1.0, 0.0, 2.0};
  mpc::QpProblem qp;
  qp.stages.resize(N + 1);
  ocp.linearise(plan, references, plan.x[0], qp);
  mpc::RiccatiQpSolver solver;
  mpc::QpSolution solution;
  solver.resize(N);
  solution.resize(N);
  mpc::QpSettings settings;
  settings.max_iterations = config.qp_max_iterations;
  settings.compute_residual_on_exit = false;  // as the controller solves it
  mpc::QpInfo info;
  for (auto _ : state) {
    info = solver.solve(qp, solution, settings);
    benchmark::DoNotOptimize(info);
    benchmark::DoNotOptimize(solution.du[0].data());
  }
  state.counters["iterations"] = info.iterations;
}
BENCHMARK(BM_RiccatiQpSolve)->Name("Controller/riccati_qp_solve")->Unit(benchmark::kMicrosecond);

// One solve from a cold start (hover) to convergence.
void solveCold(benchmark::State& state, const char* solver) {
  mpc::ControllerConfig config;
  config.solver = solver;
  mpc::RelativeState estimate;
  estimate.p_N_m = {-1.5, 0.4, 1.6};
  estimate.v_N_mps = {0.3, -0.2, 0.0};
  mpc::FrameMotion imu;
  imu.rate_N_radps = {0.0, 0.0, 0.71};
  imu.specific_force_N_mps2 = {0.0, 0.71, 9.81};
  std::vector<mpc::StageReference> references(config.horizon() + 1);
  for (auto& r : references) r.p_N_m = {-1.0, 0.0, 2.0};
  mpc::SolveInfo info;
  for (auto _ : state) {
    mpc::Controller controller(config);
    benchmark::DoNotOptimize(controller.step(0.0, estimate, imu, references, info));
  }
  state.counters["iterations"] = info.sqp_iterations;
}
void BM_SqpConverged(benchmark::State& state) { solveCold(state, "sqp"); }
BENCHMARK(BM_SqpConverged)->Name("Controller/sqp_converged")->Unit(benchmark::kMicrosecond);
void BM_IpoptSolve(benchmark::State& state) { solveCold(state, "ipopt"); }
BENCHMARK(BM_IpoptSolve)->Name("Controller/ipopt_solve")->Unit(benchmark::kMillisecond);

// One 20 s fixed-point flight, in-process: 2000 control steps, the default simulator (rate
// loop and world RK4 at 1 kHz, IMU at 200 Hz) over the paper's circling target, no log;
// the paper's loop (the baseline preset: the MPC on the newest measurement). The goal is
// stated for it; Flight/fixed_point_20s/default is the same with the default controller (the
// relative-state estimator in the loop), what coni fly and a sweep fly.
void BM_FlightFixedPoint(benchmark::State& state) {
  sim::FlightOptions options;
  options.duration_s = 20.0;
  options.keep_log = false;
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  bench::StepTimer timer(64);
  int steps = 0;
  for (auto _ : state) {
    timer.start();
    const sim::FlightResult result = sim::flyPaperLoop(circlingTarget(), window, options);
    timer.stop(state);
    steps = result.metrics.steps;
  }
  state.counters["steps"] = steps;
  timer.report(state, 50e3, 0.0);
}
BENCHMARK(BM_FlightFixedPoint)->Name("Flight/fixed_point_20s")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(10);

void BM_FlightFixedPointDefault(benchmark::State& state) {
  sim::FlightOptions options;
  options.duration_s = 20.0;
  options.keep_log = false;
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  const onboard::OnboardConfig controller = onboard::controllerPreset("default");
  bench::StepTimer timer(64);
  int steps = 0;
  for (auto _ : state) {
    timer.start();
    const sim::FlightResult result = sim::fly(circlingTarget(), controller, window, options);
    timer.stop(state);
    steps = result.metrics.steps;
  }
  state.counters["steps"] = steps;
  timer.report(state, 0.0, 0.0);
}
BENCHMARK(BM_FlightFixedPointDefault)->Name("Flight/fixed_point_20s/default")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(10);

// The default preset's whole control period on the fixed-point problem, as the vehicle runs
// it: two IMU samples (200 Hz) and one relative measurement (100 Hz, 20 ms old) handed to the
// estimator, then the controller's step (the estimator's prediction to the apply time, the
// window, the MPC). The closed loop is the circling target's; the counter input_median_us is
// the inputs' share (docs/performance.md).
void BM_OnboardDefaultPeriod(benchmark::State& state) {
  sim::SimulatorConfig sim_config = circlingTarget();
  sim_config.localisation.rate_hz = 100.0;
  sim_config.localisation.latency_s = 0.02;
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m;
  const onboard::OnboardConfig config = onboard::controllerPreset("default");
  auto make = [&] { return std::make_unique<onboard::OnboardController>(config, sim_config.vehicle, 0.0); };
  auto simulator = std::make_unique<sim::Simulator>(sim_config);
  simulator->keepImuSamples(true);
  auto controller = make();
  bench::StepTimer timer;
  std::vector<double> input_us;
  input_us.reserve(state.max_iterations);
  onboard::OnboardStepInfo info;
  for (auto _ : state) {
    const double t = simulator->time_s();
    const std::vector<sim::RelativeMeasurement> measurements = simulator->pollMeasurements();
    const std::vector<sim::ImuSample> samples = simulator->pollImuSamples();
    timer.start();
    for (const sim::RelativeMeasurement& m : measurements) controller->addMeasurement(m.stamp_s, m.arrival_s, m.state);
    for (const sim::ImuSample& sample : samples) {
      mpc::FrameMotion raw;
      raw.specific_force_N_mps2 = sample.specific_force_mps2;
      raw.rate_N_radps = sample.rate_radps;
      controller->addImu(sample.stamp_s, sample.arrival_s, raw);
    }
    input_us.push_back(1e6 * timer.split());
    const mpc::Command command =
        controller->step(t, simulator->newestMeasurement().state, simulator->imu().filtered(), window, info);
    timer.stop(state);
    simulator->submit(command);
    simulator->advance(0.01);
    if (t > 6.0) {  // start the flight again, as the other closed-loop rows do
      simulator = std::make_unique<sim::Simulator>(sim_config);
      simulator->keepImuSamples(true);
      controller = make();
    }
  }
  std::nth_element(input_us.begin(), input_us.begin() + input_us.size() / 2, input_us.end());
  state.counters["input_median_us"] = input_us.empty() ? 0.0 : input_us[input_us.size() / 2];
  timer.report(state, 0.0, 0.0);
}
BENCHMARK(BM_OnboardDefaultPeriod)->Name("Onboard/default_period/fixed_point")->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

}  // namespace
