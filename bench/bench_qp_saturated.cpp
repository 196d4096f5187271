// The QP solver under tight bounds (docs/performance.md, "Tight bounds"): every QP of three
// closed-loop flights at the thrust and rate bounds (bench/saturated_qps.hpp), solved as the
// controller solves it (warm: from the working set the controller had) and from a cold start
// (no bound in the set), by each method. Per set: the iterations' median, p99 and maximum;
// the Riccati stage steps over the horizon (`passes`: the solve's work in full recursions,
// deterministic); the solve's median and p99 (each QP's least CPU time over repeated solves,
// so that the machine's interruptions stay out); and the p99 over the QPs of the solve's time
// divided by the unconstrained solve of the same QP (its bounds removed: one Riccati
// recursion). And the flight's own step-to-step changes (bench::stepChanges): its working set
// and its rate command, to the next step and to the one after.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "saturated_qps.hpp"
#include "step_timer.hpp"

namespace {

using namespace coni;

const bench::SaturatedSet& savedSet(int which) {
  static const bench::SaturatedSet sets[3] = {bench::largeStepSet(), bench::aggressiveCircleSet(), bench::wideCircleSet()};
  return sets[which];
}

// The q-th quantile (nearest rank) of `values`.
double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const double wanted = std::ceil(q * static_cast<double>(values.size())) - 1.0;
  const std::size_t rank = static_cast<std::size_t>(std::clamp(wanted, 0.0, static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[rank];
}

// Least CPU time of one solve, in us: `batches` batches of `repeats` solves of the same QP
// from the same start, the least batch's mean, the clock's own cost taken off each batch.
double leastSolveUs(mpc::RiccatiQpSolver& solver, const mpc::QpProblem& qp, const std::vector<mpc::BoundSet>& start,
                    mpc::QpSolution& solution, const mpc::QpSettings& settings) {
  constexpr int kBatches = 5, kRepeats = 8;
  static const double clock_s = bench::threadClockOverheadSeconds();
  double least = 1e300;
  for (int b = 0; b < kBatches; ++b) {
    const double started = bench::threadCpuSeconds();
    for (int r = 0; r < kRepeats; ++r) {
      solution.active = start;  // the copy is part of the solve's time: 20 words
      benchmark::DoNotOptimize(solver.solve(qp, solution, settings));
      benchmark::DoNotOptimize(solution.du[0].data());
    }
    least = std::min(least, std::max(0.0, bench::threadCpuSeconds() - started - clock_s) / kRepeats);
  }
  return 1e6 * least;
}

// range(0): the set (0 large_step, 1 aggressive_circle, 2 wide_circle); range(1): 1 warm, 0 cold;
// range(2): 0 primal-dual (the default), 1 primal.
void BM_SaturatedQps(benchmark::State& state) {
  const bench::SaturatedSet& set = savedSet(static_cast<int>(state.range(0)));
  const bool warm = state.range(1) == 1;
  mpc::QpSettings settings;
  settings.method = state.range(2) == 0 ? mpc::QpMethod::kPrimalDualActiveSet : mpc::QpMethod::kPrimalActiveSet;
  settings.compute_residual_on_exit = false;  // as the controller solves it
  const int N = set.qps.front().qp.horizon();
  mpc::RiccatiQpSolver solver(N);
  mpc::QpSolution solution;
  solution.resize(N);
  const std::vector<mpc::BoundSet> cold(N, mpc::BoundSet{0, 0, 0, 0});
  std::vector<double> iterations, passes, solve_us, unconstrained_us, ratio;
  int unsolved = 0, stalls = 0, fallbacks = 0;
  for (auto _ : state) {
    iterations.clear(), passes.clear(), solve_us.clear(), unconstrained_us.clear(), ratio.clear();
    unsolved = stalls = fallbacks = 0;
    for (const bench::CapturedQp& captured : set.qps) {
      const std::vector<mpc::BoundSet>& start = warm ? captured.warm_start : cold;
      solution.active = start;
      const mpc::QpInfo info = solver.solve(captured.qp, solution, settings);
      unsolved += info.status != mpc::QpStatus::kSolved;
      stalls += info.least_index_iterations > 0;
      fallbacks += settings.method == mpc::QpMethod::kPrimalDualActiveSet && info.primal_iterations > 0;
      iterations.push_back(info.iterations);
      passes.push_back(static_cast<double>(info.riccati_stages) / N);
      const mpc::QpProblem free = bench::withoutBounds(captured.qp);
      const double constrained = leastSolveUs(solver, captured.qp, start, solution, settings);
      const double unconstrained = leastSolveUs(solver, free, cold, solution, settings);
      solve_us.push_back(constrained);
      unconstrained_us.push_back(unconstrained);
      ratio.push_back(constrained / unconstrained);
    }
  }
  state.counters["qps"] = static_cast<double>(set.qps.size());
  state.counters["saturated"] = set.saturated;
  state.counters["unsolved"] = unsolved;
  state.counters["stalls"] = stalls;
  state.counters["fallbacks"] = fallbacks;
  state.counters["it_median"] = quantile(iterations, 0.5);
  state.counters["it_p99"] = quantile(iterations, 0.99);
  state.counters["it_max"] = quantile(iterations, 1.0);
  state.counters["passes_median"] = quantile(passes, 0.5);
  state.counters["passes_p99"] = quantile(passes, 0.99);
  state.counters["median_us"] = quantile(solve_us, 0.5);  // the table's columns
  state.counters["p99_us"] = quantile(solve_us, 0.99);
  state.counters["free_median_us"] = quantile(unconstrained_us, 0.5);
  state.counters["p99_over_free"] = quantile(ratio, 0.99);
  const bench::StepChanges changes = bench::stepChanges(set);  // the flight's, the same in every row of a set
  state.counters["set_change_next"] = changes.set_next;
  state.counters["set_change_after"] = changes.set_after;
  state.counters["rate_change_next_radps"] = changes.rate_next_radps;
  state.counters["rate_change_after_radps"] = changes.rate_after_radps;
}
BENCHMARK(BM_SaturatedQps)
    ->Name("QP/saturated")
    ->ArgNames({"set", "warm", "primal"})
    ->ArgsProduct({{0, 1, 2}, {1, 0}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
