#pragma once
// What a sweep report draws, decided once in C++ for both the HTML page and the matplotlib
// figures (scripts/sweep-figures reads it as JSON): the colour scale from the data, which
// panels the paper's layout gets on this grid and their letters, which axis ticks fit, and
// the iso-error levels of the scatter's panel (b). Pure functions, no files.
#include <array>
#include <string>
#include <vector>

namespace coni::study {

// The heatmaps' colour scale: the range of the cells that did not fail, so that the structure
// inside a narrow range (the paper's fixed point: e from 0.041 to 0.074 m) shows. The failure
// level is drawn on the scale when it lies inside the range or just beyond it (then the scale
// runs up to it); failed cells have a colour of their own, off the scale.
struct ColourScale {
  double min_m = 0.0, max_m = 0.30;
  double threshold_m = 0.30;
  bool threshold_marked = true;  // the failure level is on the scale (min_m <= threshold_m <= max_m)
  bool from_data = false;        // false: no cell succeeded, the scale is [0, threshold]
};

// "Just beyond": the failure level is put on the scale when it is at most this share of the
// data's span above its maximum; further off, extending the scale would squash the data.
constexpr double kThresholdReachShare = 0.25;
// A scale over a single value (values within kFlatScaleBelowM, a micrometre: far below any
// printed digit) gets this half-width, so that it still has a range to spread colours over.
constexpr double kFlatScaleBelowM = 1e-6, kFlatScaleHalfWidthM = 0.0005;

// ok_errors_m: the mean error of every cell that did not fail (non-finite values are ignored).
ColourScale colourScaleFor(const std::vector<double>& ok_errors_m, double threshold_m);

// Position of e on the scale, 0 at min_m, 1 at max_m, clamped.
double scaleFraction(const ColourScale& scale, double e_m);

// Viridis at a fraction in [0, 1] (clamped) as "#rrggbb"; the failed and not-run colours.
std::string viridisHex(double fraction);
inline constexpr const char* kFailedColour = "#8b0000";
inline constexpr const char* kNotRunColour = "#dddddd";
// Whether text on the colour at `fraction` should be light (viridis is dark below about 0.55).
bool lightTextOn(double fraction);

// One heatmap panel of the paper's layout: (a-b) r-v at two omegas, (c-d) omega-r at two v,
// (e-f) omega-v at two r. Axes: 0 r, 1 v, 2 omega.
struct PanelPlan {
  char letter = 'a';
  int x_axis = 0, y_axis = 1, fixed_axis = 2;
  int fixed_index = -1;  // the fixed parameter's grid index; -1: the panel is left out
  double asked = 0.0;    // the example value asked for (the paper's or --at's)
  std::string note;      // why the panel is left out, or that the value is the grid's nearest
};

// The paper's example values of the fixed parameter, by axis, for a scheme.
std::array<std::vector<double>, 3> paperExampleValues(const std::string& scheme);

// The six panels (letters a to f, always) on a grid with `axes` values. `wanted` gives two
// example values an axis (more are allowed: panels a, b, c ... are then numbered on). Each
// value goes to its grid value when it is on the grid (to 1e-9), else to the nearest grid
// value not taken yet, noted; when the axis has no value left (one value on the grid for two
// panels), the panel is left out with its letter kept and a note, never drawn twice.
std::vector<PanelPlan> planPanels(const std::array<std::vector<double>, 3>& axes,
                                  const std::array<std::vector<double>, 3>& wanted);

// The indices of an axis's values that get a tick label, evenly every k-th from the first, so
// that no two labels overlap: a label of n characters takes n * char_px plus gap_px, centred on
// its cell of cell_px. Horizontal labels; for a vertical axis pass the line height as char_px
// and 1-character labels.
std::vector<int> tickIndices(const std::vector<std::string>& labels, double cell_px, double char_px, double gap_px);

// Panels up to this many cells along each axis print each cell's value.
constexpr int kValuesUpToCells = 8;

// The scatter's panel (b): the runs whose e lies within band_m of one of the levels (the
// paper's iso-error surfaces: 0.10, 0.05, 0.01 m on the fixed point, 0.25 and 0.20 m on the
// fixed plan). The paper's levels are kept when each lies inside the range of the successful
// runs' e; otherwise that many levels are spread evenly inside it (at 1/(n+1), 2/(n+1), ...
// of the span, rounded to 0.1 mm) and the note says so. No successful run: no levels, a note.
struct ScatterPlan {
  std::vector<double> levels_m;
  double band_m = 0.0;  // a quarter of the smallest gap between levels (one level: an eighth of the
                        // data's span): the bands never overlap
  std::string note;
};
std::vector<double> paperScatterLevels(const std::string& scheme);
ScatterPlan scatterPlanFor(const std::vector<double>& ok_errors_m, const std::vector<double>& paper_levels_m);

}  // namespace coni::study
