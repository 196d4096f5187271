#include "coni/study/report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json_read.hpp"
#include "coni/common/text.hpp"
#include "coni/study/report_layout.hpp"
#include "coni/study/results.hpp"
#include "report_web.hpp"  // generated from study/web/ by CMake

extern char** environ;

namespace coni::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The style and the script are inlined into the page: neither may close its element early.
constexpr bool closes(std::string_view text, std::string_view tag) {
  for (std::size_t i = 0; i + tag.size() <= text.size(); ++i) {
    std::size_t k = 0;
    while (k < tag.size() && (text[i + k] | 0x20) == tag[k]) ++k;  // ASCII case-insensitive; tag in lower case
    if (k == tag.size()) return true;
  }
  return false;
}
static_assert(!closes(kWebReportCss, "</style"), "study/web/report.css closes its <style> element");
static_assert(!closes(kWebReportJs, "</script"), "study/web/report.js closes its <script> element");

double number(const std::string& text) {
  if (text.empty()) return kNaN;
  try {
    return std::stod(text);
  } catch (const std::exception&) {
    return kNaN;
  }
}

// A report cell: a missing number (no runs, no error) reads "n/a", not "nan".
std::string fixedOrNa(double value, int digits) { return std::isfinite(value) ? formatFixed(value, digits) : "n/a"; }

// One results file, parsed for the report.
struct Table {
  ResultsFile file;
  std::string name, prefix, scheme, profile, motion;
  double threshold = 0.30;
  std::int64_t seeds = 1;
  std::vector<std::string> axis_text[3];  // r, v, omega as recorded
  std::vector<double> axis[3];
  // (ri, vi, wi) -> rows of that cell (one per seed present)
  std::map<std::array<int, 3>, std::vector<const ResultRow*>> cells;
  int col_e = 0, col_failed = 0;

  double cellError(const std::array<int, 3>& c, bool* present, bool* failed) const {
    const auto it = cells.find(c);
    *present = it != cells.end();
    *failed = false;
    if (!*present) return kNaN;
    double sum = 0.0;
    for (const ResultRow* row : it->second) {
      sum += number(row->fields[col_e]);
      *failed = *failed || row->fields[col_failed] == "1";
    }
    const double mean = sum / static_cast<double>(it->second.size());
    *failed = *failed || !(mean <= threshold);
    return mean;
  }
};

const char* kAxisKey[3] = {"r_m", "v_mps", "omega_radps"};
const char* kAxisLabel[3] = {"r [m]", "v [m/s]", "omega [rad/s]"};

Table loadTable(const std::string& path) {
  Table t;
  t.file = readResults(path);
  for (const JsonLeaf& v : flattenJson(t.file.header.spec_json, '.')) {
    if (v.key == "name") t.name = v.text;
    else if (v.key == "scheme") t.scheme = v.text;
    else if (v.key == "profile") t.profile = v.text;
    else if (v.key == "motion_type") t.motion = v.text;
    else if (v.key == "fail_above_m") t.threshold = number(v.text);
    else if (v.key == "seeds") t.seeds = std::stoll(v.text);
    for (int a = 0; a < 3; ++a)
      if (v.key.rfind(std::string(kAxisKey[a]) + "[", 0) == 0) {
        t.axis_text[a].push_back(v.text);
        t.axis[a].push_back(number(v.text));
      }
  }
  t.col_e = t.file.column("mean_error_m");
  t.col_failed = t.file.column("failed");
  for (const ResultRow& row : t.file.rows) {
    std::int64_t rest = row.run / t.seeds;
    const int wi = static_cast<int>(rest % static_cast<std::int64_t>(t.axis[2].size()));
    rest /= static_cast<std::int64_t>(t.axis[2].size());
    const int vi = static_cast<int>(rest % static_cast<std::int64_t>(t.axis[1].size()));
    const int ri = static_cast<int>(rest / static_cast<std::int64_t>(t.axis[1].size()));
    t.cells[{ri, vi, wi}].push_back(&row);
  }
  return t;
}

// The heatmap's plot area in the page, in CSS pixels: wide enough for 21 cells of tick
// labels every other or third value (the paper's grids), and the same for every grid.
constexpr int kPlotWidthPx = 320, kPlotHeightPx = 240;
constexpr int kLeftPx = 64, kTopPx = 8, kBottomPx = 44, kRightPx = 12;
// Tick labels are 11 px sans-serif: a digit or point is at most 7 px wide there, a line 13 px.
constexpr double kTickCharPx = 7.0, kTickLinePx = 13.0, kTickGapPx = 6.0;

std::string attr(double x) { return formatFixed(x, 2); }

// The text of a cell's value: e to the millimetre's tenth when small, else to the millimetre.
std::string cellValueText(double e) {
  if (!std::isfinite(e)) return "n/a";
  if (std::abs(e) >= 100.0) return ">100";
  return formatFixed(e, std::abs(e) < 0.1 ? 4 : 3);
}

std::string panelSvg(const Table& t, const PanelPlan& p, const ColourScale& scale, int table_index,
                     std::set<const ResultRow*>& shown) {
  const int nx = static_cast<int>(t.axis[p.x_axis].size()), ny = static_cast<int>(t.axis[p.y_axis].size());
  const double cw = static_cast<double>(kPlotWidthPx) / nx, ch = static_cast<double>(kPlotHeightPx) / ny;
  const int width = kLeftPx + kPlotWidthPx + kRightPx, height = kTopPx + kPlotHeightPx + kBottomPx;
  const bool values = nx <= kValuesUpToCells && ny <= kValuesUpToCells;
  std::ostringstream svg;
  svg << "<svg class=\"heatmap\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 " << width << " "
      << height << "\">";
  std::ostringstream marks;  // drawn over the cells, never catching their clicks
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      std::array<int, 3> c{};
      c[p.x_axis] = ix, c[p.y_axis] = iy, c[p.fixed_axis] = p.fixed_index;
      bool present = false, failed = false;
      const double e = t.cellError(c, &present, &failed);
      std::string runs;
      if (present)
        for (const ResultRow* row : t.cells.at(c)) {
          if (!runs.empty()) runs += ' ';
          runs += std::to_string(row->run);
          shown.insert(row);
        }
      const double fraction = scaleFraction(scale, e);
      const std::string fill = !present ? kNotRunColour : failed ? kFailedColour : viridisHex(fraction);
      const double x0 = kLeftPx + ix * cw, y0 = kTopPx + (ny - 1 - iy) * ch;
      svg << "<rect class=\"cell" << (failed ? " failed" : "") << (present ? "" : " not-run") << "\" x=\"" << attr(x0)
          << "\" y=\"" << attr(y0) << "\" width=\"" << attr(cw) << "\" height=\"" << attr(ch) << "\" fill=\"" << fill
          << "\" data-table=\"" << table_index << "\" data-runs=\"" << runs << "\"><title>" << kAxisKey[p.x_axis] << " "
          << t.axis_text[p.x_axis][ix] << ", " << kAxisKey[p.y_axis] << " " << t.axis_text[p.y_axis][iy] << ": e "
          << (present ? fixedOrNa(e, 4) + " m" + (failed ? " (failed)" : "") : std::string("not run")) << "</title></rect>";
      if (failed)  // a cross as well as the colour: a failure reads without telling colours apart
        marks << "<path class=\"failed-mark\" d=\"M" << attr(x0 + 0.2 * cw) << " " << attr(y0 + 0.2 * ch) << "L"
              << attr(x0 + 0.8 * cw) << " " << attr(y0 + 0.8 * ch) << "M" << attr(x0 + 0.8 * cw) << " " << attr(y0 + 0.2 * ch)
              << "L" << attr(x0 + 0.2 * cw) << " " << attr(y0 + 0.8 * ch) << "\"/>";
      if (values && present)
        marks << "<text class=\"value\" x=\"" << attr(x0 + cw / 2) << "\" y=\"" << attr(y0 + ch / 2 + 4)
              << "\" text-anchor=\"middle\" fill=\"" << (failed || lightTextOn(fraction) ? "#ffffff" : "#000000") << "\">"
              << cellValueText(e) << "</text>";
    }
  svg << marks.str();
  for (const int ix : tickIndices(t.axis_text[p.x_axis], cw, kTickCharPx, kTickGapPx))
    svg << "<text class=\"tick x\" x=\"" << attr(kLeftPx + (ix + 0.5) * cw) << "\" y=\"" << kTopPx + kPlotHeightPx + 14
        << "\" text-anchor=\"middle\">" << t.axis_text[p.x_axis][static_cast<std::size_t>(ix)] << "</text>";
  for (const int iy : tickIndices(std::vector<std::string>(static_cast<std::size_t>(ny), "x"), ch, kTickLinePx, 0.0))
    svg << "<text class=\"tick y\" x=\"" << kLeftPx - 4 << "\" y=\"" << attr(kTopPx + (ny - 1 - iy + 0.5) * ch + 4)
        << "\" text-anchor=\"end\">" << t.axis_text[p.y_axis][static_cast<std::size_t>(iy)] << "</text>";
  svg << "<text class=\"axis-label\" x=\"" << kLeftPx + kPlotWidthPx / 2 << "\" y=\"" << height - 8
      << "\" text-anchor=\"middle\">" << kAxisLabel[p.x_axis] << "</text>";
  const int mid_y = kTopPx + kPlotHeightPx / 2;
  svg << "<text class=\"axis-label\" x=\"14\" y=\"" << mid_y << "\" text-anchor=\"middle\" transform=\"rotate(-90 14 " << mid_y
      << ")\">" << kAxisLabel[p.y_axis] << "</text></svg>";
  return svg.str();
}

// Digits after the point that tell the scale's ends apart: ten steps of the last digit at least.
int scaleDigits(const ColourScale& scale) {
  const double span = scale.max_m - scale.min_m;
  if (!(span > 0.0)) return 4;
  return std::clamp(static_cast<int>(std::ceil(std::log10(10.0 / span) - 1e-9)), 3, 7);
}

// The scale under a sweep's panels: the data's range, the failure level when it is on it.
std::string scaleSvg(const ColourScale& scale) {
  const int left = 30, top = 20, bar_w = kPlotWidthPx, bar_h = 14, width = left + bar_w + 190, height = 50;
  const int digits = scaleDigits(scale);
  std::ostringstream svg;
  svg << "<svg class=\"scale\" width=\"" << width << "\" height=\"" << height << "\">";
  constexpr int kSteps = 64;
  for (int i = 0; i < kSteps; ++i)
    svg << "<rect x=\"" << attr(left + bar_w * i / static_cast<double>(kSteps)) << "\" y=\"" << top << "\" width=\""
        << attr(bar_w / static_cast<double>(kSteps) + 0.5) << "\" height=\"" << bar_h << "\" fill=\""
        << viridisHex((i + 0.5) / kSteps) << "\"/>";
  for (const double f : {0.0, 0.5, 1.0})
    svg << "<text class=\"scale-tick\" x=\"" << attr(left + bar_w * f) << "\" y=\"" << top + bar_h + 13
        << "\" text-anchor=\"middle\">" << formatFixed(scale.min_m + f * (scale.max_m - scale.min_m), digits) << "</text>";
  if (scale.threshold_marked) {
    const double x = left + bar_w * scaleFraction(scale, scale.threshold_m);
    svg << "<line class=\"threshold\" x1=\"" << attr(x) << "\" x2=\"" << attr(x) << "\" y1=\"" << top - 4 << "\" y2=\""
        << top + bar_h + 2 << "\" stroke=\"#000\" stroke-width=\"2\"/><text class=\"threshold-label\" x=\"" << attr(x)
        << "\" y=\"" << top - 6 << "\" text-anchor=\"end\">failure level " << formatNumber(scale.threshold_m)
        << " m</text>";
  }
  const int key_x = left + bar_w + 16;
  svg << "<rect x=\"" << key_x << "\" y=\"" << top << "\" width=\"14\" height=\"" << bar_h << "\" fill=\"" << kFailedColour
      << "\"/><path class=\"failed-mark\" d=\"M" << key_x + 3 << " " << top + 3 << "L" << key_x + 11 << " " << top + 11 << "M"
      << key_x + 11 << " " << top + 3 << "L" << key_x + 3 << " " << top + 11 << "\"/><text x=\"" << key_x + 18 << "\" y=\"" << top + 11
      << "\">failed</text><rect x=\"" << key_x + 62 << "\" y=\""
      << top << "\" width=\"14\" height=\"" << bar_h << "\" fill=\"" << kNotRunColour << "\"/><text x=\"" << key_x + 80
      << "\" y=\"" << top + 11 << "\">not run</text>";
  svg << "<text x=\"" << left << "\" y=\"" << top - 6 << "\">mean error e [m]</text></svg>";
  return svg.str();
}

std::string scaleNote(const ColourScale& scale) {
  if (!scale.from_data) return "No cell succeeded: the scale runs from 0 to the failure level.";
  std::string note = "The colours span the cells that succeeded, " + formatFixed(scale.min_m, scaleDigits(scale)) + " to " +
                     formatFixed(scale.max_m, scaleDigits(scale)) + " m";
  if (scale.threshold_marked) return note + ", with the failure level " + formatNumber(scale.threshold_m) + " m marked.";
  return note + "; the failure level " + formatNumber(scale.threshold_m) + " m lies beyond it, off the scale.";
}

// What the figure script draws, as one JSON object: the same panels, letters and scale as the page.
std::string layoutJson(const Table& t, const std::vector<PanelPlan>& plans, const ColourScale& scale, const ScatterPlan& scatter) {
  JsonWriter json;
  json.beginObject().beginObject("scale").value("min_m", scale.min_m).value("max_m", scale.max_m);
  json.value("threshold_m", scale.threshold_m).value("threshold_marked", scale.threshold_marked).endObject();
  json.beginArray("panels");
  for (const PanelPlan& p : plans) {
    json.beginObject().value("letter", std::string(1, p.letter)).value("x", kAxisKey[p.x_axis]).value("y", kAxisKey[p.y_axis]);
    json.value("fixed", kAxisKey[p.fixed_axis]);
    if (p.fixed_index >= 0) json.value("value", std::string_view(t.axis_text[p.fixed_axis][static_cast<std::size_t>(p.fixed_index)]));
    else json.null("value");
    json.value("note", std::string_view(p.note)).endObject();
  }
  json.endArray().beginObject("scatter").beginArray("levels_m");
  for (const double x : scatter.levels_m) json.value("", x);
  json.endArray().value("band_m", scatter.band_m).value("note", std::string_view(scatter.note)).endObject();
  json.value("values_up_to_cells", kValuesUpToCells).beginObject("axes");
  for (int a = 0; a < 3; ++a) {
    json.beginArray(kAxisKey[a]);
    for (const std::string& text : t.axis_text[a]) json.value("", std::string_view(text));
    json.endArray();
  }
  return json.endObject().endObject().text();
}

std::string jsString(const std::string& text) { return jsonQuote(text); }

void summarise(const Table& t, SchemeSummary& s) {
  s.file = t.file.path, s.scheme = t.scheme, s.name = t.name, s.threshold_m = t.threshold;
  s.grid_runs = t.file.header.runs;
  std::map<int, std::pair<std::int64_t, std::int64_t>> per_omega;
  std::array<std::map<int, std::vector<double>>, 3> errors_by_value;
  std::array<std::map<int, std::pair<std::int64_t, std::int64_t>>, 3> fail_by_value;
  for (const auto& [c, rows] : t.cells)
    for (const ResultRow* row : rows) {
      const bool failed = row->fields[t.col_failed] == "1";
      ++s.runs;
      s.failed += failed;
      auto& po = per_omega[c[2]];
      ++po.first;
      po.second += failed;
      for (int a = 0; a < 3; ++a) {
        const double e = number(row->fields[t.col_e]);
        errors_by_value[a][c[a]].push_back(std::isfinite(e) ? e : std::numeric_limits<double>::infinity());
        ++fail_by_value[a][c[a]].first;
        fail_by_value[a][c[a]].second += failed;
      }
    }
  for (const auto& [wi, counts] : per_omega) s.per_omega.push_back({t.axis[2][wi], counts.first, counts.second});
  for (int a = 0; a < 3; ++a) {
    double lo = kNaN, hi = kNaN, flo = kNaN, fhi = kNaN;
    for (auto& [i, errors] : errors_by_value[a]) {
      std::sort(errors.begin(), errors.end());
      const double median = errors[errors.size() / 2];
      lo = std::isnan(lo) ? median : std::min(lo, median), hi = std::isnan(hi) ? median : std::max(hi, median);
      const auto& f = fail_by_value[a][i];
      const double fraction = static_cast<double>(f.second) / static_cast<double>(f.first);
      flo = std::isnan(flo) ? fraction : std::min(flo, fraction), fhi = std::isnan(fhi) ? fraction : std::max(fhi, fraction);
    }
    s.effect_on_median_error_m[kAxisKey[a]] = hi - lo;
    s.effect_on_failure_fraction[kAxisKey[a]] = fhi - flo;
  }
  // Does e grow with v at a fixed omega (and r)? Count the steps v -> next v.
  std::int64_t steps = 0, grew = 0;
  for (int wi = 0; wi < static_cast<int>(t.axis[2].size()); ++wi) {
    double onset = kNaN;
    for (int vi = 0; vi < static_cast<int>(t.axis[1].size()) && std::isnan(onset); ++vi)
      for (int ri = 0; ri < static_cast<int>(t.axis[0].size()); ++ri) {
        bool present, failed;
        t.cellError({ri, vi, wi}, &present, &failed);
        if (present && failed) onset = t.axis[1][vi];
      }
    if (per_omega.count(wi)) s.failure_onset_v.push_back({t.axis[2][wi], onset});
    for (int ri = 0; ri < static_cast<int>(t.axis[0].size()); ++ri)
      for (int vi = 0; vi + 1 < static_cast<int>(t.axis[1].size()); ++vi) {
        bool p0, f0, p1, f1;
        const double e0 = t.cellError({ri, vi, wi}, &p0, &f0), e1 = t.cellError({ri, vi + 1, wi}, &p1, &f1);
        if (!p0 || !p1 || !std::isfinite(e0) || !std::isfinite(e1)) continue;
        ++steps;
        grew += e1 > e0;
      }
  }
  s.v_increasing_fraction = steps > 0 ? static_cast<double>(grew) / static_cast<double>(steps) : kNaN;
}

void runFigureScript(const ReportOptions& options, const Table& t, const std::string& layout, const std::string& prefix) {
  // The plan goes in a file, not an argument: 10000 values an axis would pass the kernel's
  // 128 kB limit on one argument.
  const std::string layout_path = (std::filesystem::path(options.out_dir) / ("." + prefix + "-layout.json")).string();
  writeFileAtomically(layout_path, layout + "\n");
  std::vector<std::string> args = {options.python, options.figure_script, "--results", t.file.path, "--out", options.out_dir,
                                   "--prefix", prefix, "--threshold", formatNumber(t.threshold), "--layout", layout_path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = (std::filesystem::path(options.out_dir) / ("." + prefix + "-figures.log")).string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, options.python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    std::filesystem::remove(layout_path);
    throw InputError("figures: cannot run " + options.python + " (install python3-matplotlib: scripts/setup)");
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  in.close();
  std::filesystem::remove(log);
  std::filesystem::remove(layout_path);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw InputError("figures: " + options.figure_script + " failed" + (last.empty() ? "" : ": " + last));
}

}  // namespace

std::vector<SchemeSummary> writeReport(const ReportOptions& options) {
  if (options.results.empty()) throw InputError("report: no results files given");
  for (const auto& [key, values] : options.at) {
    if (key != "r_m" && key != "v_mps" && key != "omega_radps")
      throw InputError("option '--at': unknown parameter '" + key + "' (known: r_m, v_mps, omega_radps)");
    if (values.empty()) throw InputError("option '--at': " + key + " needs at least one value");
  }
  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec) throw InputError(options.out_dir + ": cannot create the folder: " + ec.message());

  std::vector<Table> tables;
  std::set<std::string> prefixes;
  for (const std::string& path : options.results) {
    Table t = loadTable(path);
    std::string prefix;
    for (const char c : t.name) prefix += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '-';
    if (prefix.empty()) prefix = "sweep";
    std::string unique = prefix;
    for (int k = 2; prefixes.count(unique); ++k) unique = prefix + "-" + std::to_string(k);
    prefixes.insert(unique);
    t.prefix = unique;
    tables.push_back(std::move(t));
  }

  std::vector<SchemeSummary> summaries;
  std::ostringstream body, data;
  std::string summary_csv = "name,scheme,omega_radps,runs,failed,success_fraction\n";
  for (std::size_t ti = 0; ti < tables.size(); ++ti) {
    const Table& t = tables[ti];
    SchemeSummary s;
    summarise(t, s);
    // The scale, the panels and the scatter's levels, one decision for the page and the figures.
    std::vector<double> ok_errors;
    for (const auto& [c, rows] : t.cells) {
      bool present = false, failed = false;
      const double e = t.cellError(c, &present, &failed);
      if (present && !failed) ok_errors.push_back(e);
    }
    const ColourScale scale = colourScaleFor(ok_errors, t.threshold);
    s.scale_min_m = scale.min_m, s.scale_max_m = scale.max_m, s.failure_level_on_scale = scale.threshold_marked;
    std::array<std::vector<double>, 3> wanted = paperExampleValues(t.scheme);
    for (int a = 0; a < 3; ++a)
      if (const auto it = options.at.find(kAxisKey[a]); it != options.at.end()) wanted[static_cast<std::size_t>(a)] = it->second;
    const std::vector<PanelPlan> plans = planPanels({t.axis[0], t.axis[1], t.axis[2]}, wanted);
    const ScatterPlan scatter = scatterPlanFor(ok_errors, paperScatterLevels(t.scheme));
    const std::string dir = options.out_dir;
    auto out_path = [&](const std::string& file) { return (std::filesystem::path(dir) / file).string(); };
    // The configs of the replay commands: JSON is YAML, and --sim-config reads it.
    const std::string sim_yaml = out_path(t.prefix + "-simulator.yaml"), ctrl_yaml = out_path(t.prefix + "-controller.yaml");
    writeFileAtomically(sim_yaml, jsonMember(t.file.header.spec_json, "simulator") + "\n");
    writeFileAtomically(ctrl_yaml, jsonMember(t.file.header.spec_json, "controller") + "\n");
    s.files_written.push_back(sim_yaml);
    s.files_written.push_back(ctrl_yaml);
    if (!options.figure_script.empty()) {
      runFigureScript(options, t, layoutJson(t, plans, scale, scatter), t.prefix);
      for (const char* kind : {"-heatmaps.png", "-heatmaps.svg", "-scatter.png", "-scatter.svg"})
        s.files_written.push_back(out_path(t.prefix + kind));
    }

    const double success = s.runs ? 1.0 - static_cast<double>(s.failed) / static_cast<double>(s.runs) : kNaN;
    summary_csv += t.name + "," + t.scheme + ",," + std::to_string(s.runs) + "," + std::to_string(s.failed) + "," +
                   formatNumber(success) + "\n";
    for (const auto& po : s.per_omega)
      summary_csv += t.name + "," + t.scheme + "," + formatNumber(po.omega_radps) + "," + std::to_string(po.runs) + "," +
                     std::to_string(po.failed) + "," + formatNumber(1.0 - static_cast<double>(po.failed) / po.runs) + "\n";

    body << "<section><h2>" << escapeHtml(t.name) << " (" << escapeHtml(t.scheme) << ")</h2>\n<p>" << s.runs << " of "
         << s.grid_runs << " runs in " << escapeHtml(t.file.path) << "; profile " << escapeHtml(t.profile) << ", motion "
         << escapeHtml(t.motion) << "; success (mean error e &le; " << formatNumber(t.threshold) << " m): "
         << fixedOrNa(100.0 * success, 1) << " %. " << scaleNote(scale)
         << " Failed cells are dark red with a cross; grey: not run. Click a cell for its runs.</p>\n"
         << scaleSvg(scale) << "\n<div class=\"panels\">";
    std::set<const ResultRow*> shown;
    for (const PanelPlan& p : plans) {
      const std::string what = std::string(kAxisKey[p.x_axis]) + " &ndash; " + kAxisKey[p.y_axis] + " at " + kAxisKey[p.fixed_axis];
      if (p.fixed_index < 0) {
        body << "<figure class=\"omitted\"><div class=\"omitted-box\">(" << p.letter << ") left out</div><figcaption>("
             << p.letter << ") " << what << ": " << escapeHtml(p.note) << "</figcaption></figure>";
        continue;
      }
      body << "<figure>" << panelSvg(t, p, scale, static_cast<int>(ti), shown) << "<figcaption>(" << p.letter << ") " << what
           << " = " << t.axis_text[p.fixed_axis][static_cast<std::size_t>(p.fixed_index)]
           << (p.note.empty() ? "" : " (" + escapeHtml(p.note) + ")") << "</figcaption></figure>";
    }
    body << "</div>\n<table class=\"summary\"><tr><th>omega [rad/s]</th><th>runs</th><th>failed</th><th>success</th></tr>";
    for (const auto& po : s.per_omega)
      body << "<tr><td>" << formatNumber(po.omega_radps) << "</td><td>" << po.runs << "</td><td>" << po.failed << "</td><td>"
           << fixedOrNa(100.0 * (1.0 - static_cast<double>(po.failed) / po.runs), 1) << " %</td></tr>";
    body << "</table></section>\n";

    // The runs behind the cells, and how to replay one.
    data << (ti ? "," : "") << "{\"columns\":[";
    for (std::size_t c = 0; c < t.file.header.columns.size(); ++c) data << (c ? "," : "") << jsString(t.file.header.columns[c]);
    data << "],\"rows\":{";
    bool first = true;
    for (const ResultRow* row : shown) {
      data << (first ? "" : ",") << "\"" << row->run << "\":[";
      for (std::size_t c = 0; c < row->fields.size(); ++c) data << (c ? "," : "") << jsString(row->fields[c]);
      data << "]";
      first = false;
    }
    // Each run's replay writes its playback page beside the report.
    const std::string common = " --profile " + t.profile + " --motion " + t.motion + " --v {v_mps} --omega {omega_radps} --seed {seed} --duration {duration_s}"
                               " --sim-config " + sim_yaml + " --controller-config " + ctrl_yaml +
                               " --playback " + out_path(t.prefix + "-run{run}.html");
    std::string replay;
    if (t.scheme == "fixed-point") {
      replay = "coni fly --point {point_x_m},{point_y_m},{point_z_m}" + common;
    } else if (!t.file.header.reference_path.empty() &&
               jsonMember(jsonMember(t.file.header.spec_json, "reference"), "source") == "\"spec\"") {
      const std::string ref = out_path(t.prefix + "-r{r_m}.csv");
      replay = "coni author " + t.file.header.reference_path + " --set start.position=[{point_x_m},{point_y_m},{point_z_m}] -o " +
               ref + " && coni fly --ref " + ref + common;
    } else {
      replay = "(the reference " + t.file.header.reference_path + " translated along x to start at x = {point_x_m}) coni fly --ref REF.csv" + common;
    }
    data << "},\"replay\":" << jsString(replay) << "}";
    summaries.push_back(std::move(s));
  }

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>coni sweep report</title><style>\n"
       << kWebReportCss << "</style></head><body>\n"
          "<h1>coni sweep report</h1>\n<p>The mean tracking error e (the paper's e-bar) of each cell, its seeds' mean, on each "
          "sweep's own colour scale.</p>\n"
       << body.str() << "<div id=\"detail\">Click a cell to see its runs and the command that replays each.</div>\n"
       // The page's script reads the sweeps' runs from SWEEPS, written here before it.
       << "<script>\nconst SWEEPS=[" << data.str() << "];\n"
       << kWebReportJs << "</script>\n</body></html>\n";
  const std::string html_path = (std::filesystem::path(options.out_dir) / "index.html").string();
  writeFileAtomically(html_path, html.str());
  const std::string csv_path = (std::filesystem::path(options.out_dir) / "summary.csv").string();
  writeFileAtomically(csv_path, summary_csv);
  for (SchemeSummary& s : summaries) {
    s.files_written.push_back(html_path);
    s.files_written.push_back(csv_path);
  }
  return summaries;
}

void writeSummaryJson(JsonWriter& json, const std::vector<SchemeSummary>& summaries) {
  json.beginArray("sweeps");
  for (const SchemeSummary& s : summaries) {
    json.beginObject()
        .value("results", std::string_view(s.file))
        .value("name", std::string_view(s.name))
        .value("scheme", std::string_view(s.scheme))
        .value("grid_runs", s.grid_runs)
        .value("runs", s.runs)
        .value("failed", s.failed)
        .value("threshold_m", s.threshold_m);
    if (s.runs > 0) json.value("success_fraction", 1.0 - static_cast<double>(s.failed) / static_cast<double>(s.runs));
    else json.null("success_fraction");
    json.beginArray("per_omega");
    for (const auto& po : s.per_omega)
      json.beginObject()
          .value("omega_radps", po.omega_radps)
          .value("runs", po.runs)
          .value("failed", po.failed)
          .value("success_fraction", 1.0 - static_cast<double>(po.failed) / static_cast<double>(po.runs))
          .endObject();
    json.endArray().beginObject("effect_on_median_error_m");
    for (const auto& [k, v] : s.effect_on_median_error_m) json.value(k, v);
    json.endObject().beginObject("effect_on_failure_fraction");
    for (const auto& [k, v] : s.effect_on_failure_fraction) json.value(k, v);
    json.endObject().value("v_increasing_fraction", s.v_increasing_fraction);
    json.beginArray("failure_onset_v_mps");
    for (const auto& [omega, v] : s.failure_onset_v) json.beginObject().value("omega_radps", omega).value("v_mps", v).endObject();
    json.endArray().beginObject("colour_scale").value("min_m", s.scale_min_m).value("max_m", s.scale_max_m);
    json.value("failure_level_on_scale", s.failure_level_on_scale).endObject().beginArray("files");
    for (const std::string& f : s.files_written) json.value("", std::string_view(f));
    json.endArray().endObject();
  }
  json.endArray();
}

}  // namespace coni::study
