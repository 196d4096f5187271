#pragma once
// Feasibility of a reference against the controller's limits: speed, acceleration, thrust
// range and body rates, over its samples.
#include <string>
#include <vector>

#include "coni/common/reference.hpp"

namespace coni::trajectories {

// Defaults: the paper's controller bounds (T in [2, 20] m/s^2, |w| <= 3.14 rad/s per axis).
// Speed and acceleration limits are off (0) unless set or recorded in the reference header.
struct CheckLimits {
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double thrust_min_mps2 = 2.0;
  double thrust_max_mps2 = 20.0;
  double max_rate_xy_radps = 3.14;
  double max_rate_z_radps = 3.14;
};

struct Violation {
  std::string limit;  // e.g. "thrust_max_mps2"
  double time_s = 0.0;
  double value = 0.0;
  double bound = 0.0;
};

struct ValueAt {
  double value = 0.0;
  double time_s = 0.0;
};

struct CheckReport {
  ValueAt max_speed_mps, max_accel_mps2, thrust_min_mps2, thrust_max_mps2, max_rate_xy_radps, max_rate_z_radps;
  std::vector<Violation> violations;  // the worst sample of each limit broken
  bool feasible() const { return violations.empty(); }
};

CheckReport checkReference(const Reference& reference, const CheckLimits& limits);

}  // namespace coni::trajectories
