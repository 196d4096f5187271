#pragma once
// Private to minco/: the kinds of limit the planner keeps (one a field of Limits), in one
// table for the optimiser's samples, the exact check, the stretch and the messages.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/minco/extrema.hpp"
#include "coni/minco/planner.hpp"

namespace coni::minco {

// Relative: the round-off of a limit met exactly is not a violation.
inline constexpr double kLimitSlack = 1e-9;

// In the order they are checked (so the first violation reported is the first here).
enum LimitKind : int {
  kSpeed,
  kAccel,
  kHorizontalSpeed,
  kVerticalSpeed,
  kHorizontalAccel,
  kVerticalAccel,  // the last kinematic kind: a norm of v or a over some axes
  kThrustMax,
  kThrustMin,
  kTilt,
  kLimitKinds
};

struct LimitKindInfo {
  const char* field;  // under limits. in a spec
  int order, axes;    // kinematic kinds: derivative order, axes (1 = x, 2 = y, 4 = z)
};

inline constexpr std::array<LimitKindInfo, kLimitKinds> kLimitKindInfo = {{{"max_speed_mps", 1, 7},
                                                                           {"max_accel_mps2", 2, 7},
                                                                           {"max_horizontal_speed_mps", 1, 3},
                                                                           {"max_vertical_speed_mps", 1, 4},
                                                                           {"max_horizontal_accel_mps2", 2, 3},
                                                                           {"max_vertical_accel_mps2", 2, 4},
                                                                           {"thrust_max_mps2", 0, 0},
                                                                           {"thrust_min_mps2", 0, 0},
                                                                           {"max_rate_xy_radps", 0, 0}}};

double limitOf(const Limits& limits, int kind);  // 0: not set
const Extremum& extremumOf(const TrajectoryExtrema& extrema, int kind);

// `v` on the axes of a kinematic kind only.
inline Eigen::Vector3d masked(const Eigen::Vector3d& v, int axes) {
  return {(axes & 1) ? v.x() : 0.0, (axes & 2) ? v.y() : 0.0, (axes & 4) ? v.z() : 0.0};
}

bool broken(int kind, double value, double limit);  // beyond kLimitSlack; never for an unset limit
// At the limit or within 0.1 % of it (PlanInfo::binding).
bool binding(int kind, double value, double limit);
// "limits.max_speed_mps: 1.62 at t = 2.31 s exceeds 1.5"
std::string describeViolation(int kind, const Extremum& extremum, double limit);

struct LimitViolation {
  int kind = -1;
  Extremum extremum;
  double limit = 0.0;
};

// Every set limit broken by `trajectory`, exactly (in continuous time).
std::vector<LimitViolation> violations(const Trajectory& trajectory, const Limits& limits);

// The time stretch that would meet a broken limit if the trajectory scaled exactly.
double neededStretch(const Trajectory& trajectory, const LimitViolation& violation);

}  // namespace coni::minco
