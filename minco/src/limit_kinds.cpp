#include "limit_kinds.hpp"

#include <cmath>
#include <cstdio>

#include "coni/common/physics.hpp"

namespace coni::minco {

namespace {

// Relative: a limit this close to its value on the final trajectory is reported as binding.
constexpr double kBindingTolerance = 1e-3;
// The stretch asked for a thrust limit whose worst point the quadratic below cannot place:
// 1 % longer, and the stretch loop checks again.
constexpr double kFallbackThrustStretch = 1.01;

// The exact extremum of one kind (only what a set limit needs).
Extremum exactExtremum(const Trajectory& trajectory, int kind, double limit) {
  if (kind <= kVerticalAccel) return maximumNorm(trajectory, kLimitKindInfo[kind].order, kLimitKindInfo[kind].axes);
  if (kind == kThrustMax) return thrustExtremum(trajectory, true);
  if (kind == kThrustMin) return thrustExtremum(trajectory, false);
  // The tilt rate: the exact predicate at the limit decides; the value reported is the
  // worst point's (Dinkelbach's maximum only when broken, for the message).
  const TiltExcess excess = tiltRateExcess(trajectory, limit);
  if (excess.excess <= 0.0) return {excess.tilt_rate_radps, excess.time_s};
  return maximumTiltRate(trajectory);
}

}  // namespace

double limitOf(const Limits& l, int kind) {
  switch (kind) {
    case kSpeed: return l.max_speed_mps;
    case kAccel: return l.max_accel_mps2;
    case kHorizontalSpeed: return l.max_horizontal_speed_mps;
    case kVerticalSpeed: return l.max_vertical_speed_mps;
    case kHorizontalAccel: return l.max_horizontal_accel_mps2;
    case kVerticalAccel: return l.max_vertical_accel_mps2;
    case kThrustMax: return l.thrust_max_mps2;
    case kThrustMin: return l.thrust_min_mps2;
    case kTilt: return l.max_tilt_rate_radps;
  }
  return 0.0;
}

const Extremum& extremumOf(const TrajectoryExtrema& e, int kind) {
  switch (kind) {
    case kSpeed: return e.speed_mps;
    case kAccel: return e.accel_mps2;
    case kHorizontalSpeed: return e.horizontal_speed_mps;
    case kVerticalSpeed: return e.vertical_speed_mps;
    case kHorizontalAccel: return e.horizontal_accel_mps2;
    case kVerticalAccel: return e.vertical_accel_mps2;
    case kThrustMax: return e.thrust_max_mps2;
    case kThrustMin: return e.thrust_min_mps2;
    default: return e.tilt_rate_radps;
  }
}

bool broken(int kind, double value, double limit) {
  if (limit <= 0.0) return false;
  return kind == kThrustMin ? value < limit * (1.0 - kLimitSlack) : value > limit * (1.0 + kLimitSlack);
}

bool binding(int kind, double value, double limit) {
  return kind == kThrustMin ? value <= limit * (1.0 + kBindingTolerance) : value >= limit * (1.0 - kBindingTolerance);
}

std::string describeViolation(int kind, const Extremum& extremum, double limit) {
  char text[200];
  std::snprintf(text, sizeof text, "limits.%s: %.4g at t = %.3f s %s %.4g", kLimitKindInfo[kind].field, extremum.value,
                extremum.time_s, kind == kThrustMin ? "is below" : "exceeds", limit);
  return text;
}

std::vector<LimitViolation> violations(const Trajectory& trajectory, const Limits& limits) {
  std::vector<LimitViolation> out;
  for (int kind = 0; kind < kLimitKinds; ++kind) {
    const double limit = limitOf(limits, kind);
    if (limit <= 0.0) continue;
    const Extremum e = exactExtremum(trajectory, kind, limit);
    if (broken(kind, e.value, limit)) out.push_back({kind, e, limit});
  }
  return out;
}

// As a lap or a rest-to-rest trajectory does: speeds fall by 1/k, accelerations by 1/k^2,
// jerk by 1/k^3.
double neededStretch(const Trajectory& trajectory, const LimitViolation& v) {
  const double ratio = v.extremum.value / v.limit;
  const LimitKindInfo& info = kLimitKindInfo[v.kind];
  if (v.kind <= kVerticalAccel) return info.order == 1 ? ratio : std::sqrt(ratio);
  if (v.kind == kTilt) return std::cbrt(ratio);
  // Thrust: |s a - g| = limit for s = 1/k^2, at the worst point's acceleration a.
  const Eigen::Vector3d a = trajectory.evaluate(v.extremum.time_s, 2);
  const double A = a.squaredNorm(), B = 2.0 * kGravity_mps2 * a.z(), C = kGravity_mps2 * kGravity_mps2 - v.limit * v.limit;
  if (A <= 0.0) return kFallbackThrustStretch;
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return kFallbackThrustStretch;
  const double r1 = (-B - std::sqrt(disc)) / (2.0 * A), r2 = (-B + std::sqrt(disc)) / (2.0 * A);
  double s = -1.0;
  for (double r : {r2, r1})  // the largest root below 1 (T_max), the smallest above 0 (T_min)
    if (r > 0.0 && r < 1.0 && (v.kind == kThrustMax ? r > s : (s < 0.0 || r < s))) s = r;
  return s > 0.0 ? 1.0 / std::sqrt(s) : kFallbackThrustStretch;
}

std::string firstViolation(const TrajectoryExtrema& extrema, const Limits& limits) {
  for (int kind = 0; kind < kLimitKinds; ++kind) {
    const double limit = limitOf(limits, kind);
    const Extremum& e = extremumOf(extrema, kind);
    if (broken(kind, e.value, limit)) return describeViolation(kind, e, limit);
  }
  return "";
}

}  // namespace coni::minco
