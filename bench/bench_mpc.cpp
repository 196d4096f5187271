// Speed of the controller: one real-time step (preparation + feedback) in closed loop on the
// fixed-point and landing problems, with median and p99 over the steps as counters; one
// converged SQP solve and one Ipopt solve of the same NLP.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/trajectories/spec.hpp"

namespace {

using namespace coni;

void runClosedLoop(benchmark::State& state, const mpc::ReferenceWindow& window, const char* solver) {
  sim::SimulatorConfig sim_config;
  sim_config.motion.type = "circle";
  sim_config.motion.speed_mps = 1.0;
  sim_config.motion.yaw_rate_radps = 0.71;
  sim_config.initial_position_N_m = window.at(0.0, false).p_N_m;
  mpc::ControllerConfig config;
  config.solver = solver;
  sim::Simulator simulator(sim_config);
  mpc::Controller controller(config);
  std::vector<mpc::StageReference> references(controller.horizon() + 1);
  std::vector<double> times_us;
  mpc::SolveInfo info;
  for (auto _ : state) {
    const double t = simulator.time_s();
    const mpc::RelativeState estimate = simulator.estimatedRelativeState();
    window.fill(t, config.step_s, false, references);
    const auto start = std::chrono::steady_clock::now();
    const mpc::Command command = controller.step(t, estimate, simulator.imu().filtered(), references, info);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(seconds);
    times_us.push_back(1e6 * seconds);
    simulator.advance(command, 0.01);
    if (t > 6.0) {  // keep every run within the reference: start the flight again
      state.PauseTiming();
      simulator = sim::Simulator(sim_config);
      controller.reset();
      state.ResumeTiming();
    }
  }
  std::sort(times_us.begin(), times_us.end());
  state.counters["median_us"] = times_us[times_us.size() / 2];
  state.counters["p99_us"] = times_us[std::min(times_us.size() - 1, static_cast<std::size_t>(0.99 * times_us.size()))];
}

void BM_RtiStepFixedPoint(benchmark::State& state) {
  runClosedLoop(state, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), "rti");
}
BENCHMARK(BM_RtiStepFixedPoint)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

void BM_RtiStepLanding(benchmark::State& state) {
  static const auto authored = trajectories::author(
      trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
  runClosedLoop(state, mpc::FixedPlanWindow(authored.reference), "rti");
}
BENCHMARK(BM_RtiStepLanding)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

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
BENCHMARK(BM_SqpConverged)->Unit(benchmark::kMicrosecond);
void BM_IpoptSolve(benchmark::State& state) { solveCold(state, "ipopt"); }
BENCHMARK(BM_IpoptSolve)->Unit(benchmark::kMillisecond);

}  // namespace
