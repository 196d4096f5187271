#pragma once
// True extrema along a trajectory, exact up to round-off: on each piece the quantity (or a
// polynomial whose sign decides the limit) is a polynomial in time, whose maximum lies at an
// end or at a real root of its derivative.
//   speed, acceleration (and their horizontal and vertical parts): |v|^2, |a|^2, degree 8, 6
//   thrust T = |a - g|: T^2 is degree 6
//   tilt rate |z_B'| = |j x (a - g)| / T^2 (= sqrt(wx^2 + wy^2) for any yaw): |z_B'| <= r
//     exactly where P_r = |j x (a - g)|^2 - r^2 T^4 <= 0, degree 12
#include <Eigen/Core>

#include "coni/minco/minco.hpp"

namespace coni::minco {

struct Extremum {
  double value = 0.0;   // the maximum (for thrust_min, the minimum)
  double time_s = 0.0;  // where it is reached
};

struct TrajectoryExtrema {
  Extremum speed_mps, accel_mps2;
  Extremum horizontal_speed_mps, vertical_speed_mps;
  Extremum horizontal_accel_mps2, vertical_accel_mps2;
  Extremum thrust_min_mps2, thrust_max_mps2;
  Extremum tilt_rate_radps;
};

// Maximum over [0, duration] of the polynomial sum_k coefficients(k) t^k.
Extremum polynomialMaximum(const Eigen::VectorXd& ascending_coefficients, double duration);

// Max over the trajectory of the norm of derivative `order` (1 velocity, 2 acceleration) on
// the axes selected by `axes` (1 = x, 2 = y, 4 = z; 7 = all).
Extremum maximumNorm(const Trajectory& trajectory, int order, int axes);
// The thrust |a - g|: its maximum, or (maximum = false) its minimum.
Extremum thrustExtremum(const Trajectory& trajectory, bool maximum);
// The largest of P_r = |j x (a - g)|^2 - r^2 |a - g|^4 over the trajectory (> 0 exactly where
// the tilt rate exceeds r), and where; with the tilt rate there.
struct TiltExcess {
  double excess = 0.0;          // max P_r (m^2/s^10)
  double time_s = 0.0;
  double tilt_rate_radps = 0.0;  // at time_s
};
TiltExcess tiltRateExcess(const Trajectory& trajectory, double rate_radps);
// The maximum tilt rate, by Dinkelbach's iteration on the exact predicate above.
Extremum maximumTiltRate(const Trajectory& trajectory);

TrajectoryExtrema trajectoryExtrema(const Trajectory& trajectory);

}  // namespace coni::minco
