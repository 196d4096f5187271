#pragma once
#include <Eigen/Core>

namespace coni {

inline constexpr double kGravity_mps2 = 9.81;  // magnitude of g; g_W = (0, 0, -9.81)

inline Eigen::Vector3d gravity_W() { return {0.0, 0.0, -kGravity_mps2}; }

}  // namespace coni
