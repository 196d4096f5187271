#pragma once
// Per-iteration CPU time of the calling thread, and the percentiles the goals are stated in
// (docs/performance.md): a benchmark times each iteration with StepTimer, feeds the CPU
// time to Google Benchmark as manual time, and reports median_us, p99_us and its goals
// (goal_median_us, goal_p99_us) as counters, which `coni_bench --table` reads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <vector>

namespace coni::bench {

inline double threadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// Reading the thread's CPU clock is a system call, which on a virtual machine costs about
// 1.5 us of CPU time between two readings: the median over 1001 pairs of readings, which a
// timed interval takes off.
inline double threadClockOverheadSeconds() {
  std::vector<double> empty(1001);
  for (double& e : empty) {
    const double a = threadCpuSeconds();
    e = threadCpuSeconds() - a;
  }
  std::nth_element(empty.begin(), empty.begin() + 500, empty.end());
  return empty[500];
}

// The clock's overhead, measured once, is taken off every iteration (reported as the counter
// timer_overhead_us).
class StepTimer {
 public:
  explicit StepTimer(std::size_t expected = 4096) : overhead_s_(threadClockOverheadSeconds()) { seconds_.reserve(expected); }
  void start() {
    splits_ = 0;
    started_ = threadCpuSeconds();
  }
  // The CPU time of the iteration's first part, from start() to now. This reading costs what
  // the others do, so stop() takes it off the iteration too.
  double split() {
    ++splits_;
    return std::max(0.0, threadCpuSeconds() - started_ - overhead_s_);
  }
  // Ends the iteration: its CPU time becomes the benchmark's manual time.
  double stop(benchmark::State& state) {
    const double seconds = std::max(0.0, threadCpuSeconds() - started_ - overhead_s_ * (1 + splits_));
    state.SetIterationTime(seconds);
    seconds_.push_back(seconds);
    return seconds;
  }
  // Counters: median and 99th percentile (nearest rank) of the iterations, the share at or
  // above median + 10 us, and the goals.
  void report(benchmark::State& state, double goal_median_us, double goal_p99_us) {
    if (seconds_.empty()) return;
    std::sort(seconds_.begin(), seconds_.end());
    auto rank = [&](double q) {
      const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(seconds_.size()))) - 1;
      return 1e6 * seconds_[std::min(seconds_.size() - 1, i)];
    };
    state.counters["median_us"] = rank(0.5);
    state.counters["timer_overhead_us"] = 1e6 * overhead_s_;
    state.counters["p99_us"] = rank(0.99);
    // The share of iterations at least 10 us above the median: the slow mode of a bimodal
    // distribution (docs/performance.md, "The p99").
    const double slow_s = 1e-6 * rank(0.5) + 10e-6;
    state.counters["slow_fraction"] = static_cast<double>(seconds_.end() - std::lower_bound(seconds_.begin(), seconds_.end(), slow_s)) /
                                      static_cast<double>(seconds_.size());
    if (goal_median_us > 0.0) state.counters["goal_median_us"] = goal_median_us;
    if (goal_p99_us > 0.0) state.counters["goal_p99_us"] = goal_p99_us;
  }

 private:
  std::vector<double> seconds_;
  double started_ = 0.0, overhead_s_;
  int splits_ = 0;
};

}  // namespace coni::bench
