#pragma once
// Feasibility and consistency of a reference (docs/reference-format.md): the controller's
// limits at every sample (speed, acceleration, thrust range, body rates), the body rates the
// attitude column itself implies between consecutive samples (a jump shows there whatever
// the rate columns say), and whether the columns agree with each other: position with the
// integrated velocity, velocity with the integrated acceleration, attitude with the rates,
// thrust and attitude with the acceleration. A periodic reference is also checked across its
// seam (last sample to the first, one period later).
#include <optional>
#include <string>
#include <vector>

#include "coni/vehicles/vehicle.hpp"
#include "coni/common/reference.hpp"

namespace coni::trajectories {

// Defaults: the controller's bounds (T in [2, 20] m/s^2, |w| <= 3.14 rad/s per axis).
// Speed and acceleration limits are off (0) unless set or recorded in the reference header.
struct CheckLimits {
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double thrust_min_mps2 = vehicles::VehicleLimits{}.thrust_min_mps2;  // the paper vehicle's (vehicles/paper.yaml)
  double thrust_max_mps2 = vehicles::VehicleLimits{}.thrust_max_mps2;
  double max_rate_xy_radps = vehicles::VehicleLimits{}.rate_max_xy_radps;
  double max_rate_z_radps = vehicles::VehicleLimits{}.rate_max_z_radps;
  void visit(ConfigVisitor& v);  // each field's range (validateConfig checks them)
  void validate() const;         // thrust_min below thrust_max
};

// The tolerances of the consistency tests, per pair of consecutive samples (step h):
//   position  |p1 - p0 - h (v0 + v1) / 2 - h^2 (a0 - a1) / 12| <= 0.01 m + 1 % of |p1 - p0|
//   velocity  |v1 - v0 - h (a0 + a1) / 2| <= 0.01 m/s + 25 % of (|v1 - v0| + h (|a0| + |a1|) / 2)
//   attitude  |w_q - (w0 + w1) / 2| <= 0.02 rad/s + 10 % of max(|w_q|, |(w0 + w1) / 2|),
//             w_q = 2 log(q0^-1 q1) / h, the body rate that turns q0 into q1
//   thrust    |q (0, 0, T) - (a - g)| <= 0.01 m/s^2 + 1 % of |a - g|, per sample
// and the attitude's own rates against the rate limits with 1 % + 0.01 rad/s of slack (an
// average over the step, not a sample).
inline constexpr double kAttitudeRateSlack = 0.01;

struct Violation {
  std::string limit;  // e.g. "thrust_max_mps2", "attitude_rate_z_radps"
  double time_s = 0.0;
  double value = 0.0;
  double bound = 0.0;
};

struct Inconsistency {
  std::string what;   // position, velocity, attitude or thrust
  int row = 0;        // the sample (for a pair, the later one; 0 at the seam), counted from 0
  double time_s = 0.0;
  double residual = 0.0, tolerance = 0.0;
  bool seam = false;  // between the last sample and the first (periodic)
};

struct ValueAt {
  double value = 0.0;
  double time_s = 0.0;
};

struct CheckReport {
  ValueAt max_speed_mps, max_accel_mps2, thrust_min_mps2, thrust_max_mps2, max_rate_xy_radps, max_rate_z_radps;
  // From the attitude column: the largest per-axis body rates between consecutive samples
  // (the time is the pair's start).
  ValueAt attitude_rate_xy_radps, attitude_rate_z_radps;
  std::vector<Violation> violations;         // the worst sample of each limit broken
  std::optional<Inconsistency> inconsistency;  // the first
  bool feasible() const { return violations.empty() && !inconsistency; }
};

CheckReport checkReference(const Reference& reference, const CheckLimits& limits);

}  // namespace coni::trajectories
