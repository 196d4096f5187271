// Speed of MINCO (the banded solve, the energy gradient) and of the author step for each
// shipped spec. The solve should grow linearly with the number of pieces.
#include <benchmark/benchmark.h>

#include <random>

#include "coni/minco/minco.hpp"
#include "coni/trajectories/spec.hpp"

namespace {

struct Problem {
  coni::minco::BoundaryState head, tail;
  Eigen::Matrix3Xd waypoints;
  Eigen::VectorXd durations;
};

Problem randomProblem(int pieces) {
  std::mt19937_64 engine(7);
  std::uniform_real_distribution<double> uniform(-3.0, 3.0);
  Problem p;
  p.head.position = {uniform(engine), uniform(engine), uniform(engine)};
  p.tail.position = {uniform(engine), uniform(engine), uniform(engine)};
  p.waypoints.resize(3, pieces - 1);
  for (int i = 0; i < pieces - 1; ++i) p.waypoints.col(i) = Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine));
  p.durations = Eigen::VectorXd::Constant(pieces, 1.0);
  return p;
}

// Minco/solve/N: the coefficients from waypoints and durations (the joint-state solve).
void MincoSolve(benchmark::State& state) {
  const Problem p = randomProblem(static_cast<int>(state.range(0)));
  coni::minco::MinimumJerk minco;
  for (auto _ : state) {
    minco.solve(p.head, p.tail, p.waypoints, p.durations);
    benchmark::DoNotOptimize(minco.coefficients().data());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(MincoSolve)->Name("Minco/solve")->Arg(10)->Arg(100)->Arg(1000)->Complexity(benchmark::oN);

// Minco/energy_gradient/N: the jerk energy and its gradient in waypoints and durations,
// after a solve (the envelope form the planner uses).
void MincoEnergyGradient(benchmark::State& state) {
  const Problem p = randomProblem(static_cast<int>(state.range(0)));
  coni::minco::MinimumJerk minco;
  minco.solve(p.head, p.tail, p.waypoints, p.durations);
  coni::minco::MinimumJerk::Gradient gradient;
  for (auto _ : state) {
    benchmark::DoNotOptimize(minco.energy());
    minco.energyGradient(gradient);
    benchmark::DoNotOptimize(gradient.durations.data());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(MincoEnergyGradient)->Name("Minco/energy_gradient")->Arg(10)->Arg(100)->Arg(1000)->Complexity(benchmark::oN);

// Minco/energy_gradient_adjoint/N: the same through the general adjoint path (partials in
// the coefficients, then the adjoint solve), as any other cost takes it.
void MincoEnergyGradientAdjoint(benchmark::State& state) {
  const int pieces = static_cast<int>(state.range(0));
  const Problem p = randomProblem(pieces);
  coni::minco::MinimumJerk minco;
  minco.solve(p.head, p.tail, p.waypoints, p.durations);
  Eigen::MatrixX3d dF_dc(6 * pieces, 3);
  Eigen::VectorXd dF_dT(pieces);
  coni::minco::MinimumJerk::Gradient gradient;
  for (auto _ : state) {
    dF_dc.setZero();
    dF_dT.setZero();
    benchmark::DoNotOptimize(minco.energy());
    minco.addEnergyPartials(dF_dc, dF_dT);
    minco.propagate(dF_dc, dF_dT, gradient);
    benchmark::DoNotOptimize(gradient.durations.data());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(MincoEnergyGradientAdjoint)->Name("Minco/energy_gradient_adjoint")->Arg(10)->Arg(100)->Arg(1000)->Complexity(benchmark::oN);

// The whole author step: load, time allocation with limits (Ipopt), flatness, sampling.
void BM_Author(benchmark::State& state, const char* name) {
  const auto spec = coni::trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/" + name + ".yaml", {});
  for (auto _ : state) benchmark::DoNotOptimize(coni::trajectories::author(spec, name).reference.samples.size());
}
BENCHMARK_CAPTURE(BM_Author, landing, "landing")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Author, orbit, "orbit")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Author, figure8, "figure8")->Unit(benchmark::kMillisecond);

}  // namespace
