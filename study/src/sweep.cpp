#include "coni/study/sweep.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "coni/common/files.hpp"
#include "coni/study/parallel.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/mpc/solver_kind.hpp"

namespace coni::study {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The results file, locked for this sweep: a second sweep on the same file is refused rather
// than interleaving rows.
class AppendFile {
 public:
  explicit AppendFile(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd_ < 0) throw InputError(path + ": cannot open for appending: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw InputError(path + ": in use by another coni sweep (locked)");
    }
  }
  ~AppendFile() { ::close(fd_); }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void truncate(std::size_t bytes) {
    if (::ftruncate(fd_, static_cast<off_t>(bytes)) != 0)
      throw InputError(path_ + ": cannot drop its torn last row: " + std::strerror(errno));
  }
  // One write() per row on an O_APPEND descriptor: the row lands whole or, if the process is
  // killed inside the call, as a torn last line that the reader drops.
  void append(const std::string& line) {
    std::size_t written = 0;
    while (written < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw InputError(path_ + ": cannot append a row: " + std::strerror(errno));
      written += static_cast<std::size_t>(n);
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
};

bool rowFailed(const ResultsFile& file, const ResultRow& row) { return file.field(row, "failed") == "1"; }

}  // namespace

int availableCpus() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

int runInParallel(std::size_t count, int jobs, const std::function<void(std::size_t)>& task) {
  if (jobs <= 0) jobs = availableCpus();
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(1, count))));
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  auto worker = [&] {
    try {
      while (!stop) {
        const std::size_t i = next++;
        if (i >= count) break;
        task(i);
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  return jobs;
}

RunResult flyRun(const SweepPlan& plan, const RunPoint& point) {
  const Clock::time_point start = Clock::now();
  sim::FlightOptions flight;
  flight.duration_s = plan.flightDuration(point.r_index);
  flight.stop_at_touchdown = plan.endsOnPad(point.r_index);
  flight.keep_log = false;
  const sim::SimulatorConfig config = plan.simulatorConfig(point);
  RunResult result;
  // Everything a flight mutates is made here, for this run alone: the simulator (its motion,
  // IMU and estimate streams seeded from the run's seed), the controller, the window.
  if (plan.spec().scheme == "fixed-point") {
    const mpc::FixedPointWindow window(plan.flownPoint(point.r_index));
    result.metrics = sim::fly(config, plan.spec().controller, window, flight).metrics;
  } else {
    const mpc::FixedPlanWindow window(plan.reference(point.r_index));
    result.metrics = sim::fly(config, plan.spec().controller, window, flight).metrics;
  }
  // Failed: the paper's mean error above the threshold, or an outcome that is not a success
  // (a collision, a ground strike, a divergence, a hard landing or none).
  result.failed = !(result.metrics.mean_error_m <= plan.spec().fail_above_m) || !sim::flightSucceeded(result.metrics.outcome.outcome);
  result.wall_s = secondsSince(start);
  return result;
}

SweepSummary runSweep(const SweepPlan& plan, const SweepOptions& options) {
  const Clock::time_point start = Clock::now();
  const std::string& path = options.results_path;
  if (path.empty()) throw InputError("no results file given");
  requireOutputPath(path);  // a device (/dev/full) or a folder is refused before it is read as results
  std::unique_ptr<AppendFile> out;
  ResultsFile existing;
  if (std::filesystem::exists(path)) {
    out = std::make_unique<AppendFile>(path);
    existing = readResults(path);
    if (existing.header.spec_hash != plan.specHash())
      throw InputError(path + ": written by another sweep spec: " + specDifference(existing.header.spec_json, plan.specJson()) +
                       " (give another results file)");
    if (existing.header.shard != options.shard.text())
      throw InputError(path + ": holds shard " + existing.header.shard + ", not " + options.shard.text());
    out->truncate(existing.valid_bytes);
  }
  // A new results file is made with its first row (or at the end, when nothing is flown): a
  // spec that a flight refuses leaves no header-only file that would block the corrected spec.
  auto create = [&] {
    if (out) return;
    writeFileAtomically(path, formatHeader(plan, options.shard));
    out = std::make_unique<AppendFile>(path);
  };

  SweepSummary summary;
  summary.dropped_torn_row = existing.dropped_torn_row;
  std::set<std::int64_t> done;
  for (const ResultRow& row : existing.rows) {
    done.insert(row.run);
    summary.failed += rowFailed(existing, row);
  }
  std::vector<std::int64_t> pending;
  for (std::int64_t run = options.shard.index - 1; run < plan.runCount(); run += options.shard.count) {
    ++summary.runs;
    if (done.count(run)) ++summary.skipped;
    else pending.push_back(run);
  }
  summary.remaining = static_cast<std::int64_t>(pending.size());
  if (options.max_runs >= 0 && static_cast<std::int64_t>(pending.size()) > options.max_runs) pending.resize(options.max_runs);

  int jobs = options.jobs > 0 ? options.jobs : availableCpus();
  if (mpc::parseSolverKind(plan.spec().controller.mpc.solver) == mpc::SolverKind::kIpopt && jobs > 1) {
    jobs = 1;  // Ipopt 3.11 with MUMPS is not thread-safe
    summary.jobs_note = "controller.solver ipopt: one job (Ipopt with MUMPS is not thread-safe)";
  }

  SweepProgress progress;
  progress.total = summary.runs;
  progress.skipped = summary.skipped;
  progress.failed = summary.failed;
  std::mutex mutex;
  if (options.progress) options.progress(progress);
  summary.jobs = runInParallel(pending.size(), jobs, [&](std::size_t i) {
    const RunPoint point = plan.point(pending[i]);
    RunResult result;
    try {
      result = flyRun(plan, point);
    } catch (const InputError& error) {  // which run of which spec a flight refused
      throw InputError((plan.sweepFile().empty() ? std::string() : plan.sweepFile() + ": ") + "run " + std::to_string(point.run) +
                       " (r_m " + formatNumber(point.r_m) + ", v_mps " + formatNumber(point.v_mps) + ", omega_radps " +
                       formatNumber(point.omega_radps) + ", seed " + std::to_string(point.seed) + "): " + error.what());
    }
    const std::string row = formatRow(plan, point, result.metrics, result.failed, result.wall_s) + "\n";
    const std::lock_guard<std::mutex> lock(mutex);
    create();
    out->append(row);
    ++progress.done;
    progress.failed += result.failed;
    progress.elapsed_s = secondsSince(start);
    const double rate = progress.done / std::max(progress.elapsed_s, 1e-9);
    progress.eta_s = (static_cast<double>(pending.size()) - progress.done) / rate;
    if (options.progress) options.progress(progress);
  });

  create();
  summary.flown = progress.done;
  summary.failed = progress.failed;
  summary.remaining -= progress.done;
  summary.wall_s = secondsSince(start);
  return summary;
}

MergeSummary mergeResults(const std::vector<std::string>& inputs, const std::string& output) {
  if (inputs.empty()) throw InputError("merge: no results files given");
  std::vector<ResultsFile> files;
  for (const std::string& path : inputs) files.push_back(readResults(path));
  const ResultsFile& first = files.front();
  MergeSummary summary;
  summary.files = static_cast<int>(files.size());
  std::map<std::int64_t, std::pair<const ResultRow*, std::size_t>> rows;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const ResultsFile& file = files[f];
    if (file.header.spec_hash != first.header.spec_hash)
      throw InputError(file.path + ": another sweep spec than " + first.path + ": " +
                       specDifference(first.header.spec_json, file.header.spec_json));
    summary.torn_rows_dropped += file.dropped_torn_row;
    for (const ResultRow& row : file.rows) {
      const auto [it, inserted] = rows.emplace(row.run, std::pair{&row, f});
      if (!inserted)
        throw InputError("merge: run " + std::to_string(row.run) + " is in both " + files[it->second.second].path + " and " +
                         file.path);
    }
  }
  const std::int64_t runs = first.header.runs;
  if (static_cast<std::int64_t>(rows.size()) != runs) {
    std::int64_t missing = 0, first_missing = -1;
    for (std::int64_t run = 0; run < runs; ++run)
      if (!rows.count(run)) {
        if (first_missing < 0) first_missing = run;
        ++missing;
      }
    std::string shard_hint;
    const std::size_t slash = first.header.shard.find('/');
    if (slash != std::string::npos) {
      const std::int64_t count = std::stoll(first.header.shard.substr(slash + 1));
      if (count > 1) shard_hint = " (shard " + std::to_string(first_missing % count + 1) + "/" + std::to_string(count) + ")";
    }
    throw InputError("merge: " + std::to_string(missing) + " of " + std::to_string(runs) + " runs missing, the first run " +
                     std::to_string(first_missing) + shard_hint);
  }
  std::string text = std::string("# format: ") + kResultsFormat + "\n# spec_hash: " + first.header.spec_hash +
                     "\n# spec: " + first.header.spec_json + "\n# runs: " + std::to_string(runs) + "\n# shard: 1/1\n";
  if (!first.header.sweep_file.empty()) text += "# sweep_file: " + first.header.sweep_file + "\n";
  if (!first.header.reference_path.empty()) text += "# reference: " + first.header.reference_path + "\n";
  for (std::size_t i = 0; i < first.header.columns.size(); ++i) {
    if (i) text += ',';
    text += first.header.columns[i];
  }
  text += "\n";
  for (const auto& [run, entry] : rows) {
    text += entry.first->line + "\n";
    summary.failed += rowFailed(files[entry.second], *entry.first);
  }
  summary.runs = runs;
  writeFileAtomically(output, text);
  return summary;
}

std::string compareResults(const std::string& a_path, const std::string& b_path) {
  const ResultsFile a = readResults(a_path), b = readResults(b_path);
  if (a.header.spec_hash != b.header.spec_hash) return "spec: " + specDifference(a.header.spec_json, b.header.spec_json);
  std::map<std::int64_t, const ResultRow*> b_rows;
  for (const ResultRow& row : b.rows) b_rows[row.run] = &row;
  std::map<std::int64_t, const ResultRow*> a_rows;
  for (const ResultRow& row : a.rows) a_rows[row.run] = &row;
  for (const auto& [run, row] : a_rows) {
    const auto it = b_rows.find(run);
    if (it == b_rows.end()) return "run " + std::to_string(run) + ": only in " + a_path;
    for (std::size_t c = 0; c < a.header.columns.size(); ++c) {
      const std::string& column = a.header.columns[c];
      if (isTimingColumn(column)) continue;
      if (row->fields[c] != it->second->fields[c])
        return "run " + std::to_string(run) + ": " + column + ": " + row->fields[c] + " in " + a_path + ", " +
               it->second->fields[c] + " in " + b_path;
    }
  }
  for (const auto& [run, row] : b_rows)
    if (!a_rows.count(run)) return "run " + std::to_string(run) + ": only in " + b_path;
  return "";
}

}  // namespace coni::study
