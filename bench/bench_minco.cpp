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

void BM_MincoSolve(benchmark::State& state) {
  const Problem p = randomProblem(static_cast<int>(state.range(0)));
  coni::minco::MinimumJerk minco;
  for (auto _ : state) {
    minco.solve(p.head, p.tail, p.waypoints, p.durations);
    benchmark::DoNotOptimize(minco.coefficients().data());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_MincoSolve)->Arg(10)->Arg(100)->Arg(1000)->Complexity(benchmark::oN);

// Energy and its gradient in waypoints and durations (the adjoint solve), after a solve.
void BM_MincoEnergyGradient(benchmark::State& state) {
  const int pieces = static_cast<int>(state.range(0));
  const Problem p = randomProblem(pieces);
  coni::minco::MinimumJerk minco;
  minco.solve(p.head, p.tail, p.waypoints, p.durations);
  Eigen::MatrixX3d dF_dc(6 * pieces, 3);
  Eigen::VectorXd dF_dT(pieces);
  for (auto _ : state) {
    dF_dc.setZero();
    dF_dT.setZero();
    minco.addEnergyPartials(dF_dc, dF_dT);
    benchmark::DoNotOptimize(minco.propagate(dF_dc, dF_dT).durations.data());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_MincoEnergyGradient)->Arg(10)->Arg(100)->Arg(1000)->Complexity(benchmark::oN);

// The whole author step: load, time allocation with limits (Ipopt), flatness, sampling.
void BM_Author(benchmark::State& state, const char* name) {
  const auto spec = coni::trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/" + name + ".yaml", {});
  for (auto _ : state) benchmark::DoNotOptimize(coni::trajectories::author(spec, name).reference.samples.size());
}
BENCHMARK_CAPTURE(BM_Author, landing, "landing")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Author, orbit, "orbit")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Author, figure8, "figure8")->Unit(benchmark::kMillisecond);

}  // namespace
