// The clearance check's verdict, shared by coni check, coni fly and the playback page; apart
// from clearance.cpp so that it compiles without CGAL.
#include <cstdio>

#include "coni/geometry/clearance.hpp"

namespace coni::geometry {
namespace {

std::string describe(const char* format, const std::string& name, double value, double time_s, double other) {
  char text[240];
  std::snprintf(text, sizeof text, format, name.c_str(), value, time_s, other);
  return text;
}

}  // namespace

std::vector<std::string> clearanceFailures(const Scene& scene, const ClearanceReport& report) {
  const double margin = scene.margin_m;
  std::vector<std::string> failures;
  for (const auto& ring : report.rings) {
    if (ring.required && ring.passes.empty()) failures.push_back("ring " + ring.name + ": not crossed");
    for (const auto& pass : ring.passes)
      if (pass.clearance_m < margin)
        failures.push_back(describe("ring %s: clearance %.4f m at t = %.2f s is below the margin %.3f m", ring.name,
                                    pass.clearance_m, pass.time_s, margin));
  }
  for (const auto& box : report.boxes)
    if (box.margin_clearance_m < margin)
      failures.push_back(describe("%s: clearance %.4f m at t = %.2f s is below the margin %.3f m", box.name, box.margin_clearance_m,
                                  box.margin_time_s, margin));
  const TouchdownReport& touchdown = report.touchdown;
  for (const auto& contact : report.contacts) {
    std::string failure = describe("contact with %s (clearance %.4f m) at t = %.2f s", contact.object, contact.clearance_m,
                                   contact.time_s, 0.0);
    bool target = false;
    for (const auto& box : scene.boxes) target = target || (box.landing_target && box.name == contact.object);
    // Touching the landing target is a touchdown only where it ends a path that may land.
    if (target && touchdown.reached)
      failure += describe(", before the touchdown on %s at t = %.2f s", contact.object, touchdown.time_s, 0.0, 0.0);
    else if (target && touchdown.allowed)
      failure += ": not a touchdown (the path does not end on it)";
    else if (target)
      failure += ": not a touchdown (the path does not land)";
    failures.push_back(failure);
  }
  return failures;
}

}  // namespace coni::geometry
