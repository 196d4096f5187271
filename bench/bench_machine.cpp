// A control experiment for the p99 of the control step (docs/performance.md, "The p99"):
// a fixed, deterministic, allocation-free arithmetic workload on 64 doubles (L1-resident),
// timed per iteration with the same StepTimer as Controller/rti_step/*, its work a fixed
// count of rounds chosen so that its median is about the step's (16 us here). Its time
// cannot vary with the data, so whatever tail it shows is the machine's: interrupts, the
// host taking the virtual CPU, charged to the thread's CPU clock. No goal: a reference row.
#include <benchmark/benchmark.h>

#include "step_timer.hpp"

namespace {

// Each round moves every entry a little towards its neighbour and a constant (a convex
// combination: the values stay in [0, 1]); the rounds depend on each other.
double fixedWork(int rounds, double seed) {
  alignas(32) double x[64];
  for (int i = 0; i < 64; ++i) x[i] = seed * static_cast<double>(i) / 64.0;
  for (int r = 0; r < rounds; ++r) {
    const double first = x[0];
    for (int i = 0; i < 63; ++i) x[i] = 0.75 * x[i] + 0.125 * x[i + 1] + 0.0625;
    x[63] = 0.75 * x[63] + 0.125 * first + 0.0625;
  }
  double sum = 0.0;
  for (double v : x) sum += v;
  return sum;
}

void BM_FixedWork(benchmark::State& state) {
  const int rounds = static_cast<int>(state.range(0));
  coni::bench::StepTimer timer;
  double seed = 0.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(seed);  // the compiler cannot know the input, nor drop the result
    timer.start();
    const double result = fixedWork(rounds, seed);
    timer.stop(state);
    benchmark::DoNotOptimize(result);
  }
  timer.report(state, 0.0, 0.0);
}
// 3000 iterations as the control-step rows; the rounds give a median of about 16 us here.
BENCHMARK(BM_FixedWork)->Name("Machine/fixed_work_16us")->Arg(890)->ArgName("rounds")->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(3000);

}  // namespace
