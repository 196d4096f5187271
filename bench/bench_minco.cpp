// Speed of MINCO (the joint-state solve, the energy gradient) and of the author step for each
// shipped spec. The solve should grow linearly with the number of pieces. Goals (issue 11,
// docs/performance.md): MINCO at least as fast as GCOPTER's MINCO_S3NU measured on this
// machine (solve 1.77 us, energy and gradient 1.13 us for 10 pieces, both linear in the
// pieces); the figure-8 authored in 20 ms, the fast figure-8 in 100 ms, 144 pieces in 200 ms.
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

// GCOPTER's MINCO_S3NU on this machine, for 10 pieces (us); it is linear in the pieces.
constexpr double kGcopterSolve10_us = 1.77, kGcopterEnergyGradient10_us = 1.13;

// Minco/solve/N: the coefficients from waypoints and durations (the joint-state solve).
void MincoSolve(benchmark::State& state) {
  const Problem p = randomProblem(static_cast<int>(state.range(0)));
  coni::minco::MinimumJerk minco;
  for (auto _ : state) {
    minco.solve(p.head, p.tail, p.waypoints, p.durations);
    benchmark::DoNotOptimize(minco.coefficients().data());
  }
  state.SetComplexityN(state.range(0));
  state.counters["goal_median_us"] = kGcopterSolve10_us * static_cast<double>(state.range(0)) / 10.0;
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
  state.counters["goal_median_us"] = kGcopterEnergyGradient10_us * static_cast<double>(state.range(0)) / 10.0;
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

// The whole author step: time allocation under every limit, the exact check and stretch,
// yaw, flatness, sampling and the final check (the spec is loaded once, outside the loop).
void Author(benchmark::State& state, coni::trajectories::TrajectorySpec spec, double goal_ms) {
  bool converged = true;
  for (auto _ : state) {
    const coni::trajectories::AuthorResult result = coni::trajectories::author(spec, spec.name);
    converged = converged && result.plan.info.status != coni::minco::PlanStatus::kNotConverged;
    benchmark::DoNotOptimize(result.reference.samples.size());
  }
  if (!converged) state.SkipWithError("the optimiser did not converge");  // a goal is met converged, or not at all
  if (goal_ms > 0.0) state.counters["goal_median_us"] = 1e3 * goal_ms;
}

coni::trajectories::TrajectorySpec shipped(const char* name, const std::vector<coni::ConfigOverride>& overrides = {}) {
  return coni::trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/" + name + ".yaml", overrides);
}

// The figure-8 flown `laps` times as one closed trajectory: 18 pieces a lap.
coni::trajectories::TrajectorySpec figure8Laps(int laps) {
  coni::trajectories::TrajectorySpec spec = shipped("figure8");
  const std::vector<Eigen::Vector3d> lap = spec.waypoints;
  for (int k = 1; k < laps; ++k) {
    spec.waypoints.push_back(spec.start.position);
    spec.waypoints.insert(spec.waypoints.end(), lap.begin(), lap.end());
  }
  return spec;
}

const int kRegistered = [] {
  benchmark::RegisterBenchmark("Author/landing", Author, shipped("landing"), 0.0)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Author/orbit", Author, shipped("orbit"), 0.0)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Author/figure8", Author, shipped("figure8"), 20.0)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(
      "Author/fast_figure8", Author,
      shipped("figure8", {{"limits.max_speed_mps", "3"}, {"limits.max_accel_mps2", "6"}, {"time.rho", "200"}}), 100.0)
      ->Unit(benchmark::kMillisecond);
  for (int laps : {1, 2, 4, 8})
    benchmark::RegisterBenchmark(("Author/pieces:" + std::to_string(18 * laps)).c_str(), Author, figure8Laps(laps),
                                 laps == 8 ? 200.0 : 0.0)
        ->Unit(benchmark::kMillisecond);
  return 0;
}();

}  // namespace
