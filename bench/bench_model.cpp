// Speed of the relative model and of the world simulation.
#include <benchmark/benchmark.h>

#include "coni/mpc/reference_window.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/sim/simulator.hpp"

namespace {

coni::mpc::StateVector sampleState() {
  coni::mpc::RelativeState state;
  state.p_N_m = {-1.0, 0.2, 2.0};
  state.v_N_mps = {0.3, -0.1, 0.05};
  state.q_NB = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 3).normalized()));
  return state.toVector();
}

coni::mpc::FrameMotion sampleFrame() {
  coni::mpc::FrameMotion frame;
  frame.rate_N_radps = {0.05, -0.02, 0.7};
  frame.angular_accel_N_radps2 = {0.01, 0.0, 0.1};
  return frame;
}

void BM_DiscreteStep(benchmark::State& state) {
  const auto x = sampleState();
  const coni::mpc::InputVector u(9.9, 0.1, -0.2, 0.3);
  const auto frame = sampleFrame();
  for (auto _ : state) benchmark::DoNotOptimize(coni::mpc::discreteStep(x, u, frame, 0.1, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_DiscreteStep)->Name("Model/discrete_step")->ArgName("substeps")->Arg(1)->Arg(4);

void BM_DiscreteStepWithJacobians(benchmark::State& state) {
  const auto x = sampleState();
  const coni::mpc::InputVector u(9.9, 0.1, -0.2, 0.3);
  const auto frame = sampleFrame();
  coni::mpc::StateJacobian A;
  coni::mpc::InputJacobian B;
  for (auto _ : state) {
    benchmark::DoNotOptimize(coni::mpc::discreteStep(x, u, frame, 0.1, static_cast<int>(state.range(0)), &A, &B));
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_DiscreteStepWithJacobians)->Name("Model/discrete_step_with_jacobians")->ArgName("substeps")->Arg(1)->Arg(4);

// One 10 ms control period of the world simulation (10 rate-loop steps, IMU samples).
void BM_SimulatorControlPeriod(benchmark::State& state, const char* motion) {
  coni::sim::SimulatorConfig config;
  config.motion.type = motion;
  coni::sim::Simulator simulator(config);
  coni::mpc::Command hover;
  for (auto _ : state) {
    simulator.advance(hover, 0.01);
    benchmark::DoNotOptimize(simulator.estimatedRelativeState());
  }
}
BENCHMARK_CAPTURE(BM_SimulatorControlPeriod, circle, "circle")->Name("Simulator/control_period/circle");
BENCHMARK_CAPTURE(BM_SimulatorControlPeriod, deck, "deck")->Name("Simulator/control_period/deck");

// The simulator's share of a 20 s flight (fixed point r = 1 at z = 1 m over a circle, v 1,
// omega 0.71) in a profile (0 paper, 1 realistic): the flight's commands, recorded once, are
// replayed into a fresh simulator as the closed loop drives it (submit, 10 ms on, poll).
void BM_SimulatorFlight20s(benchmark::State& state) {
  coni::sim::SimulatorConfig config = coni::sim::loadSimulatorConfig(state.range(0) == 0 ? "paper" : "realistic", "", {});
  config.motion.type = "circle";
  config.motion.yaw_rate_radps = 0.71;
  config.initial_position_N_m = {-1.0, 0.0, 1.0};
  coni::sim::FlightOptions options;
  options.duration_s = 20.0;
  const coni::sim::FlightResult flight =
      coni::sim::flyPaperLoop(config, coni::mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
  for (auto _ : state) {
    coni::sim::Simulator simulator(config, options.duration_s);
    for (const auto& row : flight.log) {
      simulator.pollMeasurements();
      simulator.submit(row.command);
      simulator.advance(0.01);
    }
    benchmark::DoNotOptimize(simulator.trueRelativeState());
  }
}
BENCHMARK(BM_SimulatorFlight20s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace


