// coni_bench: every benchmark of bench/ in one program (Google Benchmark's flags apply).
//   --isa=baseline|avx2+fma  pins the controller's kernel variant (default: the best this CPU has)
//   --table                  prints, after the usual output, one table: name, median, p99 (CPU),
//                            the goal and whether it is met (docs/performance.md)
// Benchmarks with a per-iteration StepTimer give median and p99 of their iterations; the
// others give their mean CPU time per iteration as the median and no p99.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "coni/mpc/kernel_isa.hpp"

namespace {

struct Row {
  std::string name;
  double median_us = 0.0, p99_us = -1.0, goal_median_us = -1.0, goal_p99_us = -1.0;
  bool error = false;
};

class TableReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Aggregate) continue;
      Row row;
      row.name = run.benchmark_name();
      for (const char* suffix : {"/manual_time", "/real_time"}) {
        const auto at = row.name.find(suffix);
        if (at != std::string::npos) row.name.erase(at, std::strlen(suffix));
      }
      const auto at = row.name.find("/iterations:");
      if (at != std::string::npos) {
        const auto next = row.name.find('/', at + 1);
        row.name.erase(at, next == std::string::npos ? std::string::npos : next - at);
      }
      row.error = run.error_occurred;
      auto counter = [&](const char* key, double fallback) {
        const auto it = run.counters.find(key);
        return it == run.counters.end() ? fallback : static_cast<double>(it->second);
      };
      const double iterations = static_cast<double>(std::max<benchmark::IterationCount>(1, run.iterations));
      row.median_us = counter("median_us", 1e6 * run.cpu_accumulated_time / iterations);
      row.p99_us = counter("p99_us", -1.0);
      row.goal_median_us = counter("goal_median_us", -1.0);
      row.goal_p99_us = counter("goal_p99_us", -1.0);
      rows_.push_back(row);
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    auto time = [](double us) {
      char text[32];
      if (us < 0.0) return std::string("-");
      if (us < 1.0) std::snprintf(text, sizeof text, "%.0f ns", 1e3 * us);
      else if (us < 1e3) std::snprintf(text, sizeof text, "%.1f us", us);
      else if (us < 1e6) std::snprintf(text, sizeof text, "%.1f ms", 1e-3 * us);
      else std::snprintf(text, sizeof text, "%.2f s", 1e-6 * us);
      return std::string(text);
    };
    std::printf("\nconi benchmarks (CPU time; kernels: %s)\n", coni::mpc::kernelIsaName(coni::mpc::kernelIsa()));
    // The p99 is the host's more than the code's (docs/performance.md, "The p99"): each row's
    // p99 is also stated against the machine's own fixed-work row of the same run.
    double machine_p99_us = -1.0;
    for (const Row& row : rows_)
      if (row.name.rfind("Machine/fixed_work_16us", 0) == 0) machine_p99_us = row.p99_us;
    std::printf("%-46s %12s %12s  %-26s %s\n", "name", "median", "p99", "goal", "met");
    int met = 0, missed = 0;
    for (const Row& row : rows_) {
      std::string goal = "-", verdict = row.error ? "error" : "-";
      if (row.goal_median_us > 0.0 || row.goal_p99_us > 0.0) {
        goal.clear();
        bool ok = !row.error;
        if (row.goal_median_us > 0.0) {
          goal += "median <= " + time(row.goal_median_us);
          ok = ok && row.median_us <= row.goal_median_us;
        }
        if (row.goal_p99_us > 0.0) {
          goal += std::string(goal.empty() ? "" : ", ") + "p99 <= " + time(row.goal_p99_us);
          ok = ok && row.p99_us >= 0.0 && row.p99_us <= row.goal_p99_us;
        }
        verdict = ok ? "yes" : "NO";
        (ok ? met : missed)++;
      }
      std::printf("%-46s %12s %12s  %-26s %s\n", row.name.c_str(), time(row.median_us).c_str(), time(row.p99_us).c_str(),
                  goal.c_str(), verdict.c_str());
    }
    if (machine_p99_us > 0.0) {
      std::printf("\np99 against the machine's fixed work (Machine/fixed_work_16us, p99 %s, this run)\n",
                  time(machine_p99_us).c_str());
      for (const Row& row : rows_)
        if (row.p99_us > 0.0 && row.median_us < 1e3)  // the per-step rows (a flight's p99 is not comparable)
          std::printf("%-46s %11.2fx\n", row.name.c_str(), row.p99_us / machine_p99_us);
    }
    std::printf("goals met: %d of %d\n", met, met + missed);
    std::fflush(stdout);
  }

 private:
  std::vector<Row> rows_;
};

}  // namespace

int main(int argc, char** argv) {
  bool table = false;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--table") == 0) {
      table = true;
    } else if (std::strncmp(argv[i], "--isa=", 6) == 0) {
      const std::string name = argv[i] + 6;
      const coni::mpc::KernelIsa isa = name == "baseline" ? coni::mpc::KernelIsa::kBaseline : coni::mpc::KernelIsa::kAvx2Fma;
      if ((name != "baseline" && name != "avx2+fma") || !coni::mpc::setKernelIsa(isa)) {
        std::fprintf(stderr, "coni_bench: --isa: '%s' is not available here (baseline%s)\n", name.c_str(),
                     coni::mpc::kernelIsaAvailable(coni::mpc::KernelIsa::kAvx2Fma) ? ", avx2+fma" : "");
        return 2;
      }
    } else {
      args.push_back(argv[i]);
    }
  }
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
  benchmark::AddCustomContext("coni_kernels", coni::mpc::kernelIsaName(coni::mpc::kernelIsa()));
  if (table) {
    TableReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
  } else {
    benchmark::RunSpecifiedBenchmarks();
  }
  benchmark::Shutdown();
  return 0;
}
