#include "coni/runtime/guidance_windows.hpp"

#include <algorithm>

namespace coni::runtime {

mpc::StageReference StraightLineWindow::at(double t_s, bool) const {
  mpc::StageReference stage;  // level, yaw 0, hover input
  const Eigen::Vector3d line = to_N_m_ - from_N_m_;
  const double length = line.norm();
  const double travelled = std::clamp((t_s - origin_s_) * speed_mps_, 0.0, length);
  stage.p_N_m = from_N_m_;
  if (length > 0.0) {
    const Eigen::Vector3d direction = line / length;
    stage.p_N_m = from_N_m_ + travelled * direction;
    if (travelled < length) stage.v_N_mps = speed_mps_ * direction;
  }
  return stage;
}

void StraightLineWindow::fill(double t_s, double step_s, bool feedforward, std::vector<mpc::StageReference>& out) const {
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = at(t_s + static_cast<double>(k) * step_s, feedforward);
}

}  // namespace coni::runtime
