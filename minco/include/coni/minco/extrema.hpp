#pragma once
// True maxima of speed and acceleration along a trajectory: on each piece the squared norm
// is a polynomial, whose maximum lies at an end or at a real root of its derivative.
#include <Eigen/Core>

#include "coni/minco/minco.hpp"

namespace coni::minco {

struct Extremum {
  double value = 0.0;   // the maximum
  double time_s = 0.0;  // where it is reached
};

struct TrajectoryExtrema {
  Extremum speed_mps, accel_mps2;
  Extremum horizontal_speed_mps, vertical_speed_mps;
  Extremum horizontal_accel_mps2, vertical_accel_mps2;
};

// Maximum over [0, duration] of the polynomial sum_k coefficients(k) t^k.
Extremum polynomialMaximum(const Eigen::VectorXd& ascending_coefficients, double duration);

// Max over the trajectory of the norm of derivative `order` (1 velocity, 2 acceleration) on
// the axes selected by `axes` (1 = x, 2 = y, 4 = z; 7 = all).
Extremum maximumNorm(const Trajectory& trajectory, int order, int axes);

TrajectoryExtrema trajectoryExtrema(const Trajectory& trajectory);

}  // namespace coni::minco
