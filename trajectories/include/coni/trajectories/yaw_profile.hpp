#pragma once
// A continuous yaw for the reference: the heading a yaw mode asks for wherever that is
// defined, smooth and slow enough, unwrapped (no step at +-pi); across the rest (at rest,
// over the faced point, a heading that jumps or turns faster than allowed) a quintic blend
// that matches yaw, yaw rate and yaw acceleration at both ends and keeps |psi'| within the
// allowance. Closed laps stay continuous across their seam.
#include <vector>

#include "coni/flatness/flatness.hpp"

namespace coni::trajectories {

struct YawProfileInput {
  std::vector<double> times_s;                 // increasing sample times
  std::vector<flatness::YawDemand> demand;     // what the mode asks for at each
  std::vector<double> allowance_radps;         // the largest |psi'| allowed at each (> 0)
  bool periodic = false;
  double period_s = 0.0;                       // periodic: the sample after the last is at times_s[0] + period_s
  double initial_yaw_rad = 0.0;                // used where no heading is ever defined
};

struct YawProfile {
  std::vector<double> yaw_rad, rate_radps;  // at the sample times
  int blends = 0;                           // blended stretches
};

YawProfile planYawProfile(const YawProfileInput& input);

}  // namespace coni::trajectories
