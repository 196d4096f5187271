#pragma once
// The results file of a sweep (docs/sweeps.md): '#' header lines (format, spec hash, spec
// JSON, shard), a column row, one row per run, appended whole. Each row ends with `check`,
// the FNV-1a 32 of the row before it, so that a reader drops a torn last row (a SIGKILL or a
// power cut mid-write) and refuses a corrupt one elsewhere.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "coni/sim/closed_loop.hpp"
#include "coni/study/sweep_spec.hpp"

namespace coni::study {

inline constexpr const char* kResultsFormat = "coni-sweep-results 1";

// Shard K of N (1-based): the runs with run % N == K - 1.
struct Shard {
  std::int64_t index = 1, count = 1;
  bool contains(std::int64_t run) const { return run % count == index - 1; }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
};
Shard parseShard(const std::string& text);  // "K/N"; throws InputError

// The columns: the run's inputs, every metric of `coni fly --json` flattened (nested keys
// joined by '_': solver_time_us_median, status_counts_solved, touchdown_reached, ...), then
// failed, wall_s and check.
const std::vector<std::string>& resultColumns();
// The columns that measure wall time, so differ between identical runs.
bool isTimingColumn(const std::string& column);

// One run's row, without the trailing newline: every column, the check last.
std::string formatRow(const SweepPlan& plan, const RunPoint& point, const sim::FlightMetrics& metrics, bool failed,
                      double wall_s);

struct ResultsHeader {
  std::string format, spec_hash, spec_json, shard, sweep_file, reference_path;
  std::int64_t runs = 0;  // in the whole grid
  std::vector<std::string> columns;
};
// The header lines and the column row of a new results file.
std::string formatHeader(const SweepPlan& plan, const Shard& shard);

struct ResultRow {
  std::int64_t run = 0;
  std::vector<std::string> fields;  // one per column
  std::string line;                 // as in the file, without the newline
};

struct ResultsFile {
  std::string path;
  ResultsHeader header;
  std::vector<ResultRow> rows;      // in file order
  std::size_t valid_bytes = 0;      // the file up to the last whole, valid row
  bool dropped_torn_row = false;    // the last line was torn and is not in `rows`
  const std::string& field(const ResultRow& row, const std::string& column) const;
  int column(const std::string& name) const;  // -1 when absent
};

// Reads a results file. A torn last line (no newline, wrong field count or failed check) is
// dropped; any other bad line, a missing header or a run index outside the spec's grid is an
// InputError "path:line: what". A run that appears twice is an InputError too.
ResultsFile readResults(const std::string& path);

// The first difference between two spec JSONs, "key: A there, B here"; empty when equal.
std::string specDifference(const std::string& there_json, const std::string& here_json);

}  // namespace coni::study
