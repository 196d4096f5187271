#pragma once
// The playback page: one self-contained HTML file (data, code and style inside; it opens from
// disk and makes no request) that shows one or several flights of the same reference in 3D,
// on a timeline and in plots (docs/playback.md).
#include <optional>
#include <string>
#include <vector>

#include "coni/common/reference.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/playback/flight_log.hpp"

namespace coni::playback {

struct PageInputs {
  std::vector<FlightLog> logs;         // one, or several to compare (the same reference)
  std::optional<Reference> reference;  // drawn as the reference path; else the logs' ref_p
  std::optional<geometry::Scene> scene;  // drawn, and each log's ring passes and clearance
  // The --ref and --scene paths as the user gave them: the page names these files so, not by
  // the paths the logs' run lines recorded (empty: not given).
  std::string reference_path, scene_path;
};

inline constexpr std::size_t kMaxLogs = 8;
inline constexpr std::size_t kMaxRowsInAll = kMaxLogRows;  // the sum over the logs

// Throws InputError for no log, too many logs or rows, or logs that fly different references
// (their ref_p differ at a common time). Same inputs, same bytes. A run line's absolute paths
// are shown by their file names (the given reference_path and scene_path as given).
std::string renderPage(const PageInputs& inputs);
// renderPage, written atomically.
void writePage(const std::string& path, const PageInputs& inputs);

}  // namespace coni::playback
