// coni sweep: the paper's (r, v, omega) study (study/); merge, compare and report its results.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/study/report.hpp"
#include "coni/study/sweep.hpp"
#include "commands.hpp"

namespace coni::cli {
namespace {

std::string duration(double s) {
  if (!(s >= 0.0)) return "?";
  char out[32];
  const long t = std::lround(s);
  if (t >= 3600) std::snprintf(out, sizeof out, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else if (t >= 60) std::snprintf(out, sizeof out, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(out, sizeof out, "%lds", t);
  return out;
}

// Renders the library's progress: a bar on a terminal, a plain line now and then otherwise.
class ProgressView {
 public:
  explicit ProgressView(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO) == 1) {}
  void operator()(const study::SweepProgress& p) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const std::int64_t todo = p.total - p.skipped;
    const bool last = p.done >= todo;
    const double since = std::chrono::duration<double>(now - last_).count();
    if (tty_) {
      if (!last && since < 0.2 && p.done > 0) return;
      const int width = 30;
      const int filled = todo > 0 ? static_cast<int>(width * p.done / todo) : width;
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.resize(width, '.');
      std::fprintf(stderr, "\r[%s] %lld/%lld runs (%lld skipped), %lld failed, ETA %s   ", bar.c_str(),
                   static_cast<long long>(p.done), static_cast<long long>(todo), static_cast<long long>(p.skipped),
                   static_cast<long long>(p.failed), duration(p.eta_s).c_str());
      if (last) std::fprintf(stderr, "\n");
    } else {
      const std::int64_t decile = todo > 0 ? 10 * p.done / todo : 10;
      if (!last && decile == last_decile_ && since < 30.0) return;
      last_decile_ = decile;
      std::fprintf(stderr, "coni sweep: %lld/%lld runs (%lld skipped), %lld failed, %.0f s, ETA %s\n",
                   static_cast<long long>(p.done), static_cast<long long>(todo), static_cast<long long>(p.skipped),
                   static_cast<long long>(p.failed), p.elapsed_s, duration(p.eta_s).c_str());
    }
    std::fflush(stderr);
    last_ = now;
  }

 private:
  bool enabled_, tty_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  std::int64_t last_decile_ = -1;
};

int runCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni sweep SWEEP.yaml -o RESULTS.csv [--set KEY=VALUE] [--jobs N] [--shard K/N] [--json]",
                      "Flies every run of the sweep's (r, v, omega, seed) grid that RESULTS does not hold yet, in this\n"
                      "process on N threads, appending one row per run (docs/sweeps.md). Run it again to resume;\n"
                      "a changed spec against an existing RESULTS is refused, naming the difference.\n"
                      "Also: coni sweep merge, coni sweep compare, coni sweep report (each with --help).");
  std::string sweep_file;
  std::optional<std::string> results, vehicle, shard;
  std::vector<std::string> set;
  int jobs = 0;
  std::optional<std::uint64_t> max_runs;
  bool no_progress = false, json_output = false;
  command.positional("SWEEP.yaml", sweep_file, "the sweep spec (docs/sweeps.md)", "one sweep spec SWEEP.yaml");
  command.option("-o", results, "RESULTS.csv", "the results file (created, or resumed)");
  command.option("--set", set, "KEY=VALUE", "override a sweep key (v_mps.to=1), a simulator key (imu.rate_hz=200) "
                                            "or a controller key (controller.solver=sqp)");
  command.option("--vehicle", vehicle, "V.yaml", "the vehicle flown: paper, realistic or a vehicle YAML (the spec's simulator.vehicle)");
  command.option("--jobs", jobs, "N", "threads (default: every CPU this process may use)")->check(wholeInRange(1, kMaxJobs, " threads"));
  command.option("--shard", shard, "K/N", "fly only shard K of N: the runs with run % N == K - 1");
  command.option("--max-runs", max_runs, "N", "stop after flying N runs (the rest stays for a resume)");
  command.flag("--no-progress", no_progress, "no progress bar or lines on stderr");
  command.flag("--json", json_output, "print a summary as one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!results) throw InputError("option '-o': the results file is required");
  std::vector<ConfigOverride> overrides = setOverrides(set);
  if (vehicle) {
    if (vehicle->empty()) throw InputError("--vehicle: empty value");
    overrides.push_back({"simulator.vehicle", yamlQuoted(*vehicle), "--vehicle"});
  }
  const study::SweepPlan plan(study::loadSweepSpec(sweep_file, overrides), sweep_file);
  study::SweepOptions options;
  options.results_path = *results;
  options.jobs = jobs;
  if (shard) options.shard = study::parseShard(*shard);
  if (max_runs) options.max_runs = static_cast<std::int64_t>(*max_runs);
  ProgressView view(!no_progress);
  options.progress = [&view](const study::SweepProgress& p) { view(p); };
  const study::SweepSummary s = study::runSweep(plan, options);

  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").value("sweep", std::string_view(sweep_file));
    json.value("results", std::string_view(options.results_path)).value("shard", options.shard.text());
    json.value("jobs_asked", static_cast<std::int64_t>(jobs)).value("max_runs", options.max_runs);
    json.value("spec_hash", std::string_view(plan.specHash()));
    json.beginArray("set");
    for (const std::string& text : set) json.value("", std::string_view(text));
    json.endArray().endObject();
    json.value("grid_runs", plan.runCount()).value("runs", s.runs).value("skipped", s.skipped).value("flown", s.flown);
    json.value("remaining", s.remaining).value("failed", s.failed).value("jobs", s.jobs);
    if (s.jobs_note.empty()) json.null("jobs_note");
    else json.value("jobs_note", std::string_view(s.jobs_note));
    json.value("dropped_torn_row", s.dropped_torn_row).value("wall_s", s.wall_s);
    if (s.flown > 0) json.value("runs_per_s", s.flown / s.wall_s);
    else json.null("runs_per_s");
    out << json.endObject().text() << "\n";
  } else {
    char line[256];
    std::snprintf(line, sizeof line, "%lld runs in shard %s: %lld skipped (done before), %lld flown, %lld remaining; %lld failed; "
                  "%d jobs, %.1f s\n", static_cast<long long>(s.runs), options.shard.text().c_str(),
                  static_cast<long long>(s.skipped), static_cast<long long>(s.flown), static_cast<long long>(s.remaining),
                  static_cast<long long>(s.failed), s.jobs, s.wall_s);
    out << line;
    if (!s.jobs_note.empty()) out << s.jobs_note << "\n";
  }
  return 0;
}

int mergeCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni sweep merge A.csv B.csv ... -o ALL.csv [--json]",
                      "Joins the results of a sweep's shards into one file, in run order, checking that they\n"
                      "hold the same spec and that every run of the grid is there exactly once.");
  std::vector<std::string> inputs;
  std::optional<std::string> merged;
  bool json_output = false;
  command.positionals("RESULTS.csv", inputs, "the shards' results files", "one or more results files");
  command.option("-o", merged, "ALL.csv", "the merged results (written atomically)");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!merged) throw InputError("option '-o': the merged results file is required");
  requireOutputPath(*merged);  // a device or a folder before the inputs are read
  const study::MergeSummary s = study::mergeResults(inputs, *merged);
  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").beginArray("results");
    for (const std::string& p : inputs) json.value("", std::string_view(p));
    json.endArray().value("output", *merged).endObject();
    json.value("files", s.files).value("runs", s.runs).value("failed", s.failed).value("torn_rows_dropped", s.torn_rows_dropped);
    out << json.endObject().text() << "\n";
  } else {
    out << "merged " << s.files << " files: " << s.runs << " runs, " << s.failed << " failed -> " << *merged << "\n";
  }
  return 0;
}

int compareCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni sweep compare A.csv B.csv [--json]",
                      "Whether two results files hold the same spec and the same runs with the same rows, the\n"
                      "timing columns (solver times, wall_s, check) aside. Exit 0 when they do, 1 otherwise.");
  std::string a, b;
  bool json_output = false;
  command.positional("A.csv", a, "one results file", "two results files A.csv B.csv");
  command.positional("B.csv", b, "the other", "two results files A.csv B.csv");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  const std::string difference = study::compareResults(a, b);
  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").value("a", std::string_view(a)).value("b", std::string_view(b)).endObject();
    json.value("same", difference.empty());
    if (difference.empty()) json.null("difference");
    else json.value("difference", std::string_view(difference));
    out << json.endObject().text() << "\n";
  } else {
    out << (difference.empty() ? "same rows (timing columns aside)" : "DIFFERENT: " + difference) << "\n";
  }
  return difference.empty() ? 0 : 1;
}

// The figure script: $CONI_SWEEP_FIGURES, the installed copy beside the executable
// (share/coni/sweep-figures), else the source tree's.
std::string figureScript() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("CONI_SWEEP_FIGURES")) return env;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = exe.parent_path() / CONI_DATA_FROM_BIN / "sweep-figures";
    if (fs::is_regular_file(installed, error)) return installed.lexically_normal().string();
  }
  return std::string(CONI_SOURCE_DIR) + "/scripts/sweep-figures";
}

int reportCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni sweep report RESULTS.csv [MORE.csv ...] -o DIR [--at KEY=A,B] [--json]",
                      "The paper's figures from results files: heatmaps of the mean error over two parameters with\n"
                      "the third at two example values (panels a-f, on a colour scale from the data), the 3D scatter\n"
                      "of the successful runs and of iso-error levels (PNG and SVG, by matplotlib), one self-contained\n"
                      "HTML page (click a cell: its runs' metrics and replay commands, which write playback pages),\n"
                      "and the success fraction per scheme and per omega (summary.csv).");
  study::ReportOptions options;
  std::optional<std::string> out_dir;
  std::vector<std::string> at;
  bool no_figures = false, json_output = false;
  command.positionals("RESULTS.csv", options.results, "results files (coni sweep -o)", "one or more results files");
  command.option("-o", out_dir, "DIR", "the report folder");
  command.option("--at", at, "KEY=A,B", "example values of a fixed parameter (r_m, v_mps, omega_radps)");
  command.flag("--no-figures", no_figures, "skip the PNG and SVG figures (no python3-matplotlib needed)");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!out_dir) throw InputError("option '-o': the report folder is required");
  options.out_dir = *out_dir;
  for (const std::string& text : at) {
    const std::size_t equals = text.find('=');
    if (equals == std::string::npos) throw InputError("option '--at': expected KEY=A,B, got '" + text + "'");
    std::vector<double>& values = options.at[text.substr(0, equals)];
    std::stringstream list(text.substr(equals + 1));
    std::string item;
    while (std::getline(list, item, ',')) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      if (item.empty() || *end != '\0' || !std::isfinite(x))
        throw InputError("option '--at': '" + item + "' in '" + text + "' is not a number");
      values.push_back(x);
    }
  }
  if (!no_figures) {
    options.figure_script = figureScript();
    if (!std::filesystem::exists(options.figure_script))
      throw InputError("figures: no script at " + options.figure_script + " (set CONI_SWEEP_FIGURES, or --no-figures)");
  }
  const std::vector<study::SchemeSummary> summaries = study::writeReport(options);
  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").beginArray("results");
    for (const std::string& p : options.results) json.value("", std::string_view(p));
    json.endArray().value("output", std::string_view(options.out_dir)).value("figures", !options.figure_script.empty());
    json.endObject();
    study::writeSummaryJson(json, summaries);
    out << json.endObject().text() << "\n";
  } else {
    char line[160];
    for (const study::SchemeSummary& s : summaries) {
      std::snprintf(line, sizeof line, "%s (%s): %lld of %lld runs, success %.1f %%\n", s.name.c_str(), s.scheme.c_str(),
                    static_cast<long long>(s.runs), static_cast<long long>(s.grid_runs),
                    s.runs ? 100.0 * (1.0 - static_cast<double>(s.failed) / s.runs) : 0.0);
      out << line << "  omega [rad/s]  success\n";
      for (const auto& po : s.per_omega) {
        std::snprintf(line, sizeof line, "  %13.2f  %6.1f %%\n", po.omega_radps,
                      100.0 * (1.0 - static_cast<double>(po.failed) / po.runs));
        out << line;
      }
    }
    out << "report in " << options.out_dir << "/index.html\n";
  }
  return 0;
}

}  // namespace

int sweepCommand(const std::vector<std::string>& argv, std::ostream& out) {
  if (!argv.empty()) {
    const std::vector<std::string> rest(argv.begin() + 1, argv.end());
    if (argv[0] == "merge") return mergeCommand(rest, out);
    if (argv[0] == "report") return reportCommand(rest, out);
    if (argv[0] == "compare") return compareCommand(rest, out);
  }
  return runCommand(argv, out);
}

}  // namespace coni::cli
