#include "flight_inputs.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "coni/common/error.hpp"
#include "coni/common/json.hpp"
#include "coni/trajectories/check.hpp"

namespace coni::cli {

Eigen::Vector3d parsePointOption(const std::string& option, const std::string& text) {
  Eigen::Vector3d p;
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  if (!text.empty() && text.back() == ',') items.push_back("");
  bool ok = items.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    char* end = nullptr;
    p(i) = std::strtod(items[i].c_str(), &end);
    ok = !items[i].empty() && *end == '\0' && std::isfinite(p(i));
  }
  if (!ok) throw InputError("option '--" + option + "': expected X,Y,Z in metres in N (three numbers), got '" + text + "'");
  for (int i = 0; i < 3; ++i)
    if (std::abs(p(i)) > 100.0)
      throw InputError("option '--" + option + "': each coordinate must be within +-100 m, got " + formatNumber(p(i)));
  return p;
}

void requireReferenceWithinLimits(const Reference& reference, const std::string& path, const mpc::ControllerConfig& c) {
  trajectories::CheckLimits limits;
  limits.max_speed_mps = reference.max_speed_mps;
  limits.max_accel_mps2 = reference.max_accel_mps2;
  limits.thrust_min_mps2 = c.thrust_min_mps2;
  limits.thrust_max_mps2 = c.thrust_max_mps2;
  limits.max_rate_xy_radps = c.rate_max_xy_radps;
  limits.max_rate_z_radps = c.rate_max_z_radps;
  const trajectories::CheckReport report = trajectories::checkReference(reference, limits);
  if (report.feasible()) return;
  char line[300];
  if (report.violations.empty()) {  // its columns disagree (check's consistency tests)
    const trajectories::Inconsistency& bad = *report.inconsistency;
    std::snprintf(line, sizeof line, "%s: fails coni check: its %s columns disagree at t = %.3f s; --force flies it anyway", path.c_str(),
                  bad.what.c_str(), bad.time_s);
    throw InputError(line);
  }
  const trajectories::Violation& v = report.violations.front();
  std::snprintf(line, sizeof line, "%s: fails coni check against the controller's limits: %s %.4g at t = %.3f s beyond %.4g; --force flies it anyway",
                path.c_str(), v.limit.c_str(), v.value, v.time_s, v.bound);
  throw InputError(line);
}

}  // namespace coni::cli
