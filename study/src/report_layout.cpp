#include "coni/study/report_layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string_view>

#include "coni/common/error.hpp"
#include "coni/common/text.hpp"

namespace coni::study {
namespace {

const char* const kKey[3] = {"r_m", "v_mps", "omega_radps"};

std::vector<double> finiteOnly(const std::vector<double>& values) {
  std::vector<double> out;
  for (const double x : values)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

bool sameValue(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); }

std::string levelsText(const std::vector<double>& levels) {
  std::string out;
  for (const double x : levels) out += (out.empty() ? "" : ", ") + formatNumber(x);
  return out;
}

}  // namespace

ColourScale colourScaleFor(const std::vector<double>& ok_errors_m, double threshold_m) {
  ColourScale s;
  s.threshold_m = threshold_m;
  const std::vector<double> ok = finiteOnly(ok_errors_m);
  if (ok.empty()) {
    s.min_m = 0.0, s.max_m = threshold_m, s.threshold_marked = true, s.from_data = false;
    return s;
  }
  s.from_data = true;
  double lo = *std::min_element(ok.begin(), ok.end()), hi = *std::max_element(ok.begin(), ok.end());
  if (hi - lo < kFlatScaleBelowM) {
    const double middle = 0.5 * (lo + hi);
    lo = std::max(0.0, middle - kFlatScaleHalfWidthM), hi = lo + 2.0 * kFlatScaleHalfWidthM;
  }
  const double span = hi - lo;
  s.threshold_marked = threshold_m >= lo && threshold_m <= hi + kThresholdReachShare * span;
  s.min_m = lo;
  s.max_m = s.threshold_marked ? std::max(hi, threshold_m) : hi;
  return s;
}

double scaleFraction(const ColourScale& scale, double e_m) {
  const double span = scale.max_m - scale.min_m;
  if (!(span > 0.0) || !std::isfinite(e_m)) return 0.0;
  return std::clamp((e_m - scale.min_m) / span, 0.0, 1.0);
}

std::string viridisHex(double fraction) {
  // matplotlib's viridis at nine even stops, interpolated linearly between them.
  static const int stops[9][3] = {{68, 1, 84},    {71, 45, 123},  {59, 82, 139},  {44, 114, 142}, {33, 145, 140},
                                  {40, 174, 128}, {94, 201, 98},  {173, 220, 48}, {253, 231, 37}};
  const double x = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0) * 8.0;
  const int i = std::min(7, static_cast<int>(x));
  const double f = x - i;
  auto channel = [&](int c) { return static_cast<int>(std::lround(stops[i][c] + f * (stops[i + 1][c] - stops[i][c]))); };
  char out[8];
  std::snprintf(out, sizeof out, "#%02x%02x%02x", channel(0), channel(1), channel(2));
  return out;
}

bool lightTextOn(double fraction) { return fraction < 0.55; }

std::array<std::vector<double>, 3> paperExampleValues(const std::string& scheme) {
  // The paper's captions: omega 0.31 and 0.71, v 0.3 and 0.7, r 0.3 and 0.7 (point) or 3.3
  // and 3.7 (landing).
  return {scheme == "fixed-plan" ? std::vector<double>{3.3, 3.7} : std::vector<double>{0.3, 0.7},
          std::vector<double>{0.3, 0.7}, std::vector<double>{0.31, 0.71}};
}

std::vector<PanelPlan> planPanels(const std::array<std::vector<double>, 3>& axes,
                                  const std::array<std::vector<double>, 3>& wanted) {
  std::vector<PanelPlan> out;
  char letter = 'a';
  // The paper's order: the omega panels (r-v), the v panels (omega-r), the r panels (omega-v).
  const int order[3][3] = {{2, 0, 1}, {1, 2, 0}, {0, 2, 1}};  // fixed, x, y
  for (const auto& [fixed, x, y] : order) {
    const std::vector<double>& grid = axes[fixed];
    std::vector<PanelPlan> group;
    std::vector<bool> taken(grid.size(), false);
    for (const double asked : wanted[fixed]) {
      PanelPlan p;
      p.letter = letter++;
      p.x_axis = x, p.y_axis = y, p.fixed_axis = fixed, p.asked = asked;
      group.push_back(p);
    }
    // Values on the grid first, so that an off-grid value never takes another's exact place.
    for (PanelPlan& p : group)
      for (std::size_t i = 0; i < grid.size(); ++i)
        if (!taken[i] && sameValue(grid[i], p.asked)) {
          p.fixed_index = static_cast<int>(i), taken[i] = true;
          break;
        }
    for (PanelPlan& p : group) {
      if (p.fixed_index >= 0) continue;
      int best = -1;
      for (std::size_t i = 0; i < grid.size(); ++i)
        if (!taken[i] && (best < 0 || std::abs(grid[i] - p.asked) < std::abs(grid[static_cast<std::size_t>(best)] - p.asked)))
          best = static_cast<int>(i);
      if (best >= 0) {
        p.fixed_index = best, taken[static_cast<std::size_t>(best)] = true;
        p.note = std::string(kKey[fixed]) + " " + formatNumber(p.asked) + " is not on this grid: its nearest free value";
      } else {
        std::string shown;
        for (const PanelPlan& q : group)
          if (q.fixed_index >= 0) shown += std::string(shown.empty() ? "" : ", ") + "(" + q.letter + ")";
        p.note = "left out: " + std::string(kKey[fixed]) + " has " + std::to_string(grid.size()) + " value" +
                 (grid.size() == 1 ? "" : "s") + " on this grid" + (shown.empty() ? "" : ", shown in " + shown);
      }
    }
    out.insert(out.end(), group.begin(), group.end());
  }
  return out;
}

std::vector<int> tickIndices(const std::vector<std::string>& labels, double cell_px, double char_px, double gap_px) {
  if (labels.empty()) return {};
  if (!(cell_px > 0.0)) throw std::invalid_argument("tickIndices: cell_px must be positive");
  std::size_t longest = 0;
  for (const std::string& l : labels) longest = std::max(longest, l.size());
  // Two labels k cells apart have their centres k * cell_px apart and need half of each
  // width, at most the longest's, plus the gap.
  const double need = static_cast<double>(longest) * char_px + gap_px;
  const int step = std::max(1, static_cast<int>(std::ceil(need / cell_px - 1e-9)));
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(labels.size()); i += step) out.push_back(i);
  return out;
}

std::vector<double> paperScatterLevels(const std::string& scheme) {
  // The paper's scatter captions: 0.10 (red), 0.05 (green), 0.01 (blue) m on the fixed
  // point, 0.25 (red) and 0.20 (green) m on the landing.
  return scheme == "fixed-plan" ? std::vector<double>{0.25, 0.20} : std::vector<double>{0.10, 0.05, 0.01};
}

ScatterPlan scatterPlanFor(const std::vector<double>& ok_errors_m, const std::vector<double>& paper_levels_m) {
  ScatterPlan plan;
  const std::vector<double> ok = finiteOnly(ok_errors_m);
  if (ok.empty() || paper_levels_m.empty()) {
    plan.note = ok.empty() ? "no run succeeded: no iso-error levels to show" : "no levels asked";
    return plan;
  }
  const double lo = *std::min_element(ok.begin(), ok.end()), hi = *std::max_element(ok.begin(), ok.end());
  const double span = hi - lo;
  const bool inside = std::all_of(paper_levels_m.begin(), paper_levels_m.end(), [&](double x) { return x >= lo && x <= hi; });
  if (inside) {
    plan.levels_m = paper_levels_m;
  } else {
    const std::size_t n = paper_levels_m.size();
    for (std::size_t k = 0; k < n; ++k) {
      const double x = lo + span * static_cast<double>(n - k) / static_cast<double>(n + 1);  // highest first, as the paper lists them
      const double rounded = std::round(x * 1e4) / 1e4;
      if (plan.levels_m.empty() || !sameValue(plan.levels_m.back(), rounded)) plan.levels_m.push_back(rounded);
    }
    plan.note = "the paper's levels " + levelsText(paper_levels_m) + " m are not all inside the successful runs' e (" +
                formatFixed(lo, 4) + " to " + formatFixed(hi, 4) + " m): levels spread evenly inside it";
  }
  std::vector<double> sorted = plan.levels_m;
  std::sort(sorted.begin(), sorted.end());
  double gap = span;
  for (std::size_t i = 1; i < sorted.size(); ++i) gap = std::min(gap, sorted[i] - sorted[i - 1]);
  plan.band_m = sorted.size() > 1 ? gap / 4.0 : span / 8.0;
  if (!(plan.band_m > 0.0)) plan.band_m = 1e-4;  // every successful run has the same e: a band that holds it
  return plan;
}

}  // namespace coni::study
