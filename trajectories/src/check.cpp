#include "coni/trajectories/check.hpp"

#include <algorithm>
#include <cmath>

namespace coni::trajectories {

CheckReport checkReference(const Reference& reference, const CheckLimits& limits) {
  CheckReport report;
  report.thrust_min_mps2.value = INFINITY;
  auto raise = [](ValueAt& worst, double value, double t) {
    if (value > worst.value) worst = {value, t};
  };
  for (const ReferenceSample& s : reference.samples) {
    raise(report.max_speed_mps, s.v_N_mps.norm(), s.t_s);
    raise(report.max_accel_mps2, s.a_N_mps2.norm(), s.t_s);
    raise(report.thrust_max_mps2, s.thrust_mps2, s.t_s);
    if (s.thrust_mps2 < report.thrust_min_mps2.value) report.thrust_min_mps2 = {s.thrust_mps2, s.t_s};
    raise(report.max_rate_xy_radps, std::max(std::abs(s.rate_B_radps.x()), std::abs(s.rate_B_radps.y())), s.t_s);
    raise(report.max_rate_z_radps, std::abs(s.rate_B_radps.z()), s.t_s);
  }
  // A relative slack of 1e-9 absorbs the round-off of limits met exactly.
  auto over = [&](const char* name, const ValueAt& worst, double bound) {
    if (bound > 0.0 && worst.value > bound * (1.0 + 1e-9)) report.violations.push_back({name, worst.time_s, worst.value, bound});
  };
  over("max_speed_mps", report.max_speed_mps, limits.max_speed_mps);
  over("max_accel_mps2", report.max_accel_mps2, limits.max_accel_mps2);
  over("thrust_max_mps2", report.thrust_max_mps2, limits.thrust_max_mps2);
  if (report.thrust_min_mps2.value < limits.thrust_min_mps2 * (1.0 - 1e-9))
    report.violations.push_back({"thrust_min_mps2", report.thrust_min_mps2.time_s, report.thrust_min_mps2.value, limits.thrust_min_mps2});
  over("max_rate_xy_radps", report.max_rate_xy_radps, limits.max_rate_xy_radps);
  over("max_rate_z_radps", report.max_rate_z_radps, limits.max_rate_z_radps);
  return report;
}

}  // namespace coni::trajectories
