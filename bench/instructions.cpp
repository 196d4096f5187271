// coni_instructions: the workloads of the instruction-count gate (docs/performance.md,
// "Instruction counts"), each run a fixed number of times with callgrind collecting only
// inside the calls, so that set-up and the simulator that drives a closed loop are not
// counted. Run it under
//   valgrind --tool=callgrind --collect-atstart=no build/bench/coni_instructions
// (scripts/bench --instructions does, and bench/instructions.py reads the dumps): after each
// workload it dumps callgrind's counts under the workload's name and prints one JSON line,
//   {"workload": NAME, "calls": N}
// --set=gate (the default) runs the CI gate's workloads, --set=all adds the 20 s flight;
// --only=NAME runs one.
// Instruction counts are deterministic for one binary on one kernel variant: the variant is
// pinned (--isa, default avx2+fma), and the first line names it with the compiler and flags.
// Exit 77 (a skip) when the variant is not available on this CPU.
#include <valgrind/callgrind.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/kernel_isa.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/simulator.hpp"
#include "saturated_qps.hpp"

namespace {

using namespace coni;

// Collects inside one scope: callgrind's counts grow only between these toggles.
struct Collect {
  Collect() { CALLGRIND_TOGGLE_COLLECT; }
  ~Collect() { CALLGRIND_TOGGLE_COLLECT; }
  Collect(const Collect&) = delete;
  Collect& operator=(const Collect&) = delete;
};

void finish(const char* name, long calls) {
  CALLGRIND_DUMP_STATS_AT(name);  // the counts since the last dump, under this name; then zero
  std::printf("{\"workload\": \"%s\", \"calls\": %ld}\n", name, calls);
  std::fflush(stdout);
}

// Results are stored here so that the compiler cannot drop the work that made them.
volatile double g_sink = 0.0;

// The paper's circling target (v 1 m/s, omega 0.71 rad/s), as the benchmarks fly it.
sim::SimulatorConfig circlingTarget() {
  sim::SimulatorConfig config;
  config.motion.type = "circle";
  config.motion.speed_mps = 1.0;
  config.motion.yaw_rate_radps = 0.71;
  return config;
}

// Controller/rti_step/fixed_point: the MPC step in closed loop; the first `warm` steps (the
// cold start) are not counted.
void mpcStep(int warm, int calls) {
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  sim::SimulatorConfig sim_config = circlingTarget();
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m;
  mpc::ControllerConfig config;
  config.solver = "rti";
  sim::Simulator simulator(sim_config);
  mpc::Controller controller(config);
  std::vector<mpc::StageReference> references(controller.horizon() + 1);
  mpc::SolveInfo info;
  for (int k = 0; k < warm + calls; ++k) {
    const double t = simulator.time_s();
    const mpc::RelativeState estimate = simulator.estimatedRelativeState();
    window.fill(t, config.step_s, false, references);
    mpc::Command command;
    if (k < warm) {
      command = controller.step(t, estimate, simulator.imu().filtered(), references, info);
    } else {
      Collect collect;
      command = controller.step(t, estimate, simulator.imu().filtered(), references, info);
    }
    simulator.advance(command, 0.01);
  }
  finish("mpc_step", calls);
}

// Controller/riccati_qp_solve: the QP solve alone on one fixed-point QP, the same each call.
void qpSolve(int calls) {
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
  solver.solve(qp, solution, settings);       // warm: first-touch of the buffers
  for (int k = 0; k < calls; ++k) {
    Collect collect;
    solver.solve(qp, solution, settings);
  }
  finish("qp_solve", calls);
}

// QP/saturated (bench/bench_qp_saturated.cpp): the first second of the large-step flight's
// QPs (100, the most saturated part), each solved once as the controller solved it (warm:
// from its working set) or from no working set (cold). The flight that forms them is not
// counted.
void qpSaturated(bool warm) {
  static const bench::SaturatedSet set = bench::largeStepSet(100);  // one flight for both workloads
  const int N = set.qps.front().qp.horizon();
  mpc::RiccatiQpSolver solver(N);
  mpc::QpSolution solution;
  solution.resize(N);
  mpc::QpSettings settings;
  settings.compute_residual_on_exit = false;  // as the controller solves it
  const std::vector<mpc::BoundSet> cold(N, mpc::BoundSet{0, 0, 0, 0});
  double sink = 0.0;
  for (const bench::CapturedQp& captured : set.qps) {
    solution.active = warm ? captured.warm_start : cold;
    Collect collect;
    sink += solver.solve(captured.qp, solution, settings).iterations;
  }
  g_sink = sink;
  finish(warm ? "qp_saturated_warm" : "qp_saturated_cold", static_cast<long>(set.qps.size()));
}

// BM_EstimatorControlPeriod/2: one 10 ms period of the estimator on the default preset's
// filter with the raw frame: two IMU samples, every other period a
// measurement 50 ms late (a roll-back over 10 samples), the command, the output. The first
// `warm` periods fill its history.
void estimatorPeriod(int warm, int calls) {
  // The default preset's filter, whatever the library's own defaults: the count is the
  // default controller's.
  estimation::EstimatorConfig config = onboard::controllerPreset("default").estimator.filter;
  config.frame_source = "raw";
  config.estimate_world_bias = true;
  estimation::RelativeStateEstimator estimator(config, 0.02);
  mpc::FrameMotion imu;
  imu.rate_N_radps = {0.0, 0.0, 0.4};
  mpc::RelativeState measured;
  measured.p_N_m = {0.0, 0.0, 2.0};
  mpc::Command command;
  command.rate_B_radps = {0.0, 0.0, 0.4};
  auto period = [&](long k) {
    const double t = 0.01 * static_cast<double>(k);
    estimator.addImu(t - 0.005, imu);
    estimator.addImu(t, imu);
    if (k % 2 == 0) estimator.addMeasurement(t - 0.05, measured, true);
    estimator.addCommand(t + 0.02, command);
    return estimator.estimate(t).state.p_N_m.x();
  };
  double sink = 0.0;
  for (long k = 0; k < warm; ++k) sink += period(k);
  for (long k = warm; k < warm + calls; ++k) {  // even count: as many periods with a measurement as without
    Collect collect;
    sink += period(k);
  }
  g_sink = sink;
  finish("estimator_period", calls);
}

// Onboard/default_period/fixed_point: the default preset's whole control period (two IMU
// samples and one 20 ms old measurement into the estimator, then its step: the estimator's
// prediction, the window, the MPC) in closed loop. `inputs_only` counts the estimator's
// inputs alone (the period up to the step), the same deterministic loop.
void defaultPeriod(int warm, int calls, bool inputs_only) {
  sim::SimulatorConfig sim_config = circlingTarget();
  sim_config.localisation.rate_hz = 100.0;
  sim_config.localisation.latency_s = 0.02;
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m;
  const onboard::OnboardConfig config = onboard::controllerPreset("default");
  sim::Simulator simulator(sim_config);
  simulator.keepImuSamples(true);
  onboard::OnboardController controller(config, sim_config.vehicle, 0.0);
  onboard::OnboardStepInfo info;
  for (int k = 0; k < warm + calls; ++k) {
    const double t = simulator.time_s();
    const std::vector<sim::RelativeMeasurement> measurements = simulator.pollMeasurements();
    const std::vector<sim::ImuSample> samples = simulator.pollImuSamples();
    std::vector<mpc::FrameMotion> raw(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      raw[i].specific_force_N_mps2 = samples[i].specific_force_mps2;
      raw[i].rate_N_radps = samples[i].rate_radps;
    }
    const mpc::RelativeState newest = simulator.newestMeasurement().state;
    const mpc::FrameMotion filtered = simulator.imu().filtered();
    mpc::Command command;
    {
      if (k >= warm) CALLGRIND_TOGGLE_COLLECT;
      for (const sim::RelativeMeasurement& m : measurements) controller.addMeasurement(m.stamp_s, m.arrival_s, m.state);
      for (std::size_t i = 0; i < samples.size(); ++i) controller.addImu(samples[i].stamp_s, samples[i].arrival_s, raw[i]);
      if (k >= warm && inputs_only) CALLGRIND_TOGGLE_COLLECT;
      command = controller.step(t, newest, filtered, window, info);
      if (k >= warm && !inputs_only) CALLGRIND_TOGGLE_COLLECT;
    }
    simulator.submit(command);
    simulator.advance(0.01);
  }
  finish(inputs_only ? "default_period_inputs" : "default_period", calls);
}

// Flight/fixed_point_20s/default: one whole flight with the default controller (the 20 s of
// the benchmark, or a shorter one for the CI gate: the same loop, its start included).
void flight(const char* name, double duration_s) {
  sim::FlightOptions options;
  options.duration_s = duration_s;
  options.keep_log = false;
  const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
  const onboard::OnboardConfig controller = onboard::controllerPreset("default");
  int steps = 0;
  {
    Collect collect;
    steps = sim::fly(circlingTarget(), controller, window, options).metrics.steps;
  }
  g_sink = steps;
  finish(name, 1);
}

}  // namespace

int main(int argc, char** argv) {
  std::string isa_name = "avx2+fma";
  std::string only;
  bool all = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--isa=", 6) == 0) {
      isa_name = argv[i] + 6;
    } else if (std::strcmp(argv[i], "--set=all") == 0) {
      all = true;
    } else if (std::strcmp(argv[i], "--set=gate") == 0) {
      all = false;
    } else if (std::strncmp(argv[i], "--only=", 7) == 0) {
      only = argv[i] + 7;
    } else {
      std::fprintf(stderr, "coni_instructions: unknown argument '%s' (known: --isa=baseline|avx2+fma, --set=gate|all, --only=WORKLOAD)\n", argv[i]);
      return 2;
    }
  }
  if (isa_name != "baseline" && isa_name != "avx2+fma") {
    std::fprintf(stderr, "coni_instructions: --isa: unknown variant '%s' (known: baseline, avx2+fma)\n", isa_name.c_str());
    return 2;
  }
  const mpc::KernelIsa isa = isa_name == "baseline" ? mpc::KernelIsa::kBaseline : mpc::KernelIsa::kAvx2Fma;
  if (!mpc::setKernelIsa(isa)) {
    std::fprintf(stderr, "coni_instructions: --isa: the %s kernels are not available on this CPU or in this build\n",
                 isa_name.c_str());
    return 77;
  }
#if defined(__x86_64__)
  const char* arch = "x86_64";
#else
  const char* arch = "other";
#endif
  std::printf("{\"arch\": \"%s\", \"isa\": \"%s\", \"compiler\": \"%s\", \"build_type\": \"%s\", \"flags\": \"%s\", \"under_valgrind\": %s}\n",
              arch, mpc::kernelIsaName(mpc::kernelIsa()), CONI_COMPILER, CONI_BUILD_TYPE, CONI_CXX_FLAGS,
              RUNNING_ON_VALGRIND ? "true" : "false");
  std::fflush(stdout);
  CALLGRIND_DUMP_STATS_AT("setup");  // whatever ran before the workloads (nothing is collected)
  // The gate's set (CI: a few seconds of valgrind) has a 1 s flight; --set=all adds the 20 s
  // one (about 0.9 G instructions, half a minute of callgrind). A workload's calls are fixed
  // here: a closed loop's calls differ, so the count is part of the ceiling.
  auto want = [&](const char* name) { return only.empty() || only == name; };
  if (want("qp_solve")) qpSolve(20);
  if (want("qp_saturated_warm")) qpSaturated(true);
  if (want("qp_saturated_cold")) qpSaturated(false);
  if (want("mpc_step")) mpcStep(20, 20);
  if (want("estimator_period")) estimatorPeriod(70, 20);
  if (want("default_period_inputs")) defaultPeriod(30, 20, true);
  if (want("default_period")) defaultPeriod(30, 20, false);
  if (want("flight_1s_default")) flight("flight_1s_default", 1.0);
  if (all && want("flight_20s_default")) flight("flight_20s_default", 20.0);
  return 0;
}
