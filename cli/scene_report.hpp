#pragma once
// The clearance check's report, shared by `coni check --scene` and `coni fly --scene`.
#include <ostream>
#include <string>
#include <vector>

#include "coni/common/json.hpp"
#include "coni/geometry/clearance.hpp"

namespace coni::cli {

// Checks `poses` against the scene and writes the report (into `json` when given, else as
// text). `landing`: the path may end with a touchdown on the scene's landing target
// (geometry::ClearanceOptions). With lap_period_s > 0 the ring passes are also counted per
// lap. Returns the failures (geometry::clearanceFailures).
std::vector<std::string> reportScene(const geometry::Scene& scene, const std::vector<geometry::Pose>& poses, bool landing,
                                     double lap_period_s, JsonWriter* json, std::ostream& text);

}  // namespace coni::cli
