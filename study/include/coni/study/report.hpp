#pragma once
// The paper's figures and tables from results files: for each file (one scheme), heatmaps of
// the mean error over two parameters with the third at two example values (the paper's
// fixed-point and fixed-plan figures, panels a to f), the 3D scatter of the successful runs
// and of the runs near iso-error levels (PNG and SVG through the matplotlib script), one
// self-contained HTML page where a click on a cell shows its runs' metrics and the command that
// replays them (writing each run's playback page), and the success fractions per scheme and
// omega. What is drawn (panels, letters, colour scale, levels) is decided in report_layout.hpp.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "coni/common/json.hpp"

namespace coni::study {

struct ReportOptions {
  std::vector<std::string> results;       // one results file per scheme (or several sweeps)
  std::string out_dir;
  // The example values of the fixed parameter ("r_m", "v_mps", "omega_radps"); one off the
  // grid takes the nearest grid value no other panel shows (planPanels). Empty: the paper's
  // (r 0.3, 0.7 for a point, 3.3, 3.7 for a plan; v 0.3, 0.7; omega 0.31, 0.71).
  std::map<std::string, std::vector<double>> at;
  std::string figure_script;               // empty: no PNG/SVG
  std::string python = "/usr/bin/python3";
};

struct SchemeSummary {
  std::string file, scheme, name;
  std::int64_t runs = 0, failed = 0, grid_runs = 0;
  double threshold_m = 0.30;
  struct PerOmega {
    double omega_radps;
    std::int64_t runs, failed;
  };
  std::vector<PerOmega> per_omega;
  // How much each parameter moves the outcome: the range over its values of the median
  // mean error and of the failure fraction (the other two parameters pooled).
  std::map<std::string, double> effect_on_median_error_m, effect_on_failure_fraction;
  // Over omega, r: the share of steps v -> v + 0.1 where the cell's mean error grew.
  double v_increasing_fraction = 0.0;
  // Per omega: the smallest v with a failing run (any r), or NaN when none fails.
  std::vector<std::pair<double, double>> failure_onset_v;
  // The heatmaps' colour scale (report_layout.hpp): the succeeded cells' e range, and whether
  // the failure level is drawn on it.
  double scale_min_m = 0.0, scale_max_m = 0.0;
  bool failure_level_on_scale = false;
  std::vector<std::string> files_written;
};

// Writes DIR/index.html, DIR/summary.csv, DIR/<name>-simulator.yaml and -controller.yaml (for
// the replay commands, which write DIR/<name>-run<RUN>.html) and, with a figure script, DIR/<name>-heatmaps.{png,svg} and
// DIR/<name>-scatter.{png,svg}. Throws InputError for unreadable results or a failed script.
std::vector<SchemeSummary> writeReport(const ReportOptions& options);

void writeSummaryJson(JsonWriter& json, const std::vector<SchemeSummary>& summaries);

}  // namespace coni::study
