#include "scene_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "coni/common/error.hpp"

namespace coni::cli {

std::vector<std::string> reportScene(const geometry::Scene& scene, const std::vector<geometry::Pose>& poses, bool landing,
                                     double lap_period_s, JsonWriter* json, std::ostream& text) {
  geometry::ClearanceOptions options;
  options.landing = landing;
  const geometry::ClearanceReport report = geometry::checkClearance(scene, poses, options);
  const double margin = scene.margin_m;
  const std::vector<std::string> failures = geometry::clearanceFailures(scene, report);
  const geometry::TouchdownReport& touchdown = report.touchdown;

  // Laps: which rings each lap crossed.
  int laps = 0;
  std::vector<std::set<std::string>> crossed;
  if (lap_period_s > 0.0 && !poses.empty()) {
    // A flight of n laps logs up to one step short of n periods.
    const double step = poses.size() > 1 ? poses[1].t_s - poses[0].t_s : 0.0;
    laps = static_cast<int>(std::floor((poses.back().t_s + step) / lap_period_s + 1e-9));
    crossed.resize(std::max(laps, 0));
    for (const auto& ring : report.rings)
      for (const auto& pass : ring.passes) {
        const int lap = static_cast<int>(std::floor(pass.time_s / lap_period_s));
        if (lap < laps) crossed[lap].insert(ring.name);
      }
  }

  if (json) {
    json->beginObject("scene").value("name", scene.name).value("margin_m", margin).value("min_clearance_m", report.min_clearance_m)
        .value("closest_object", report.closest_object).value("closest_time_s", report.closest_time_s);
    json->beginArray("rings");
    for (const auto& ring : report.rings) {
      double least = INFINITY;
      for (const auto& pass : ring.passes) least = std::min(least, pass.clearance_m);
      json->beginObject().value("name", ring.name).value("crossed", !ring.passes.empty())
          .value("time_s", ring.passes.empty() ? NAN : ring.passes.front().time_s)
          .value("min_clearance_m", ring.passes.empty() ? ring.min_clearance_m : least)
          .value("crossings", static_cast<int>(ring.passes.size()));
      json->beginArray("passes");
      for (const auto& pass : ring.passes)
        json->beginObject().value("time_s", pass.time_s).value("clearance_m", pass.clearance_m).value("offset_m", pass.offset_m).endObject();
      json->endArray().endObject();
    }
    json->endArray().beginArray("boxes");
    for (const auto& box : report.boxes)
      json->beginObject().value("name", box.name).value("min_clearance_m", box.min_clearance_m).value("time_s", box.time_s)
          .value("margin_clearance_m", box.margin_clearance_m).endObject();
    json->endArray().beginArray("contacts");
    for (const auto& contact : report.contacts)
      json->beginObject().value("object", contact.object).value("time_s", contact.time_s).value("clearance_m", contact.clearance_m).endObject();
    json->endArray();
    if (touchdown.reached)
      json->beginObject("touchdown").value("object", touchdown.object).value("time_s", touchdown.time_s)
          .value("approach_time_s", touchdown.approach_time_s).endObject();
    else
      json->null("touchdown");
    if (lap_period_s > 0.0) {
      json->beginArray("laps");
      for (int lap = 0; lap < laps; ++lap) json->beginObject().value("lap", lap + 1).value("rings_crossed", static_cast<int>(crossed[lap].size())).endObject();
      json->endArray();
    }
    json->beginArray("failures");
    for (const auto& failure : failures) json->value("", failure);
    json->endArray().value("passed", failures.empty()).endObject();
    return failures;
  }

  char line[256];
  std::snprintf(line, sizeof line, "scene %s: least clearance %.4f m (%s at t = %.2f s), margin %.3f m\n", scene.name.c_str(),
                report.min_clearance_m, report.closest_object.c_str(), report.closest_time_s, margin);
  text << line;
  for (const auto& ring : report.rings) {
    std::snprintf(line, sizeof line, "  ring %-10s %zu crossing(s)", ring.name.c_str(), ring.passes.size());
    text << line;
    for (const auto& pass : ring.passes) {
      std::snprintf(line, sizeof line, "  [t %.2f s, clearance %.4f m]", pass.time_s, pass.clearance_m);
      text << line;
    }
    text << "\n";
  }
  for (const auto& box : report.boxes) {
    std::snprintf(line, sizeof line, "  %-14s least clearance %.4f m at t = %.2f s\n", box.name.c_str(), box.min_clearance_m, box.time_s);
    text << line;
  }
  if (touchdown.reached) {
    std::snprintf(line, sizeof line, "  touchdown on %s at t = %.2f s (final approach from t = %.2f s)\n", touchdown.object.c_str(),
                  touchdown.time_s, touchdown.approach_time_s);
    text << line;
  }
  for (int lap = 0; lap < laps; ++lap) {
    std::snprintf(line, sizeof line, "  lap %d: %zu of %zu rings crossed\n", lap + 1, crossed[lap].size(), report.rings.size());
    text << line;
  }
  for (const auto& failure : failures) text << "  FAILED: " << failure << "\n";
  return failures;
}

}  // namespace coni::cli
