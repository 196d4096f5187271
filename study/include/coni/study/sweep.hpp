#pragma once
// Runs a sweep: every run of the grid (or of one shard) that the results file does not hold
// yet, in-process on `jobs` threads, each flight with its own simulator, controller and
// random streams, so that a row depends only on its inputs and seed, never on the jobs or
// the order. Rows are appended whole as they finish; running it again resumes.
#include <cstdint>
#include <functional>
#include <string>

#include "coni/study/parallel.hpp"
#include "coni/study/results.hpp"
#include "coni/study/sweep_spec.hpp"

namespace coni::study {

struct SweepProgress {
  std::int64_t total = 0;    // runs in this shard
  std::int64_t skipped = 0;  // already in the results file
  std::int64_t done = 0;     // flown now
  std::int64_t failed = 0;   // failed among skipped and done
  double elapsed_s = 0.0;
  double eta_s = -1.0;       // remaining, from the rate so far; < 0 until known
};

struct SweepOptions {
  std::string results_path;
  int jobs = 0;      // 0: every CPU this process may use
  Shard shard;
  std::int64_t max_runs = -1;  // stop after flying this many (for tests and estimates); < 0: all
  // Called after each run (and once before the first) from a worker thread, one call at a time.
  std::function<void(const SweepProgress&)> progress;
};

struct SweepSummary {
  std::int64_t runs = 0, skipped = 0, flown = 0, failed = 0, remaining = 0;
  int jobs = 0;             // threads used
  std::string jobs_note;    // why fewer than asked, if so
  bool dropped_torn_row = false;
  double wall_s = 0.0;
};

// Throws InputError (exit 2) when the results file holds another spec ("names the first
// difference"), another shard, or is in use by another sweep; a flight that throws stops
// the sweep with its error after the rows already written.
SweepSummary runSweep(const SweepPlan& plan, const SweepOptions& options);

// One run, as the sweep flies it: (metrics, failed).
struct RunResult {
  sim::FlightMetrics metrics;
  bool failed = false;
  double wall_s = 0.0;
};
RunResult flyRun(const SweepPlan& plan, const RunPoint& point);

// Joins shard results into one file (rows in run order), atomically. Throws InputError when
// the specs differ, a run is missing (naming how many and the first) or appears twice.
struct MergeSummary {
  std::int64_t runs = 0, failed = 0;
  int files = 0, torn_rows_dropped = 0;
};
MergeSummary mergeResults(const std::vector<std::string>& inputs, const std::string& output);

// Whether two results files hold the same runs with the same rows, timing columns aside:
// empty when they do, else the first difference.
std::string compareResults(const std::string& a_path, const std::string& b_path);

}  // namespace coni::study
