#include "coni/mpc/reference_window.hpp"

#include <algorithm>
#include <cmath>

#include "coni/common/error.hpp"
#include "coni/common/rotation.hpp"

namespace coni::mpc {

FixedPointWindow::FixedPointWindow(const Eigen::Vector3d& p_N_m, double yaw_rad) {
  point_.p_N_m = p_N_m;
  point_.q_NB = quaternionFromYawPitchRoll(yaw_rad, 0.0, 0.0);
}

void FixedPointWindow::fill(double, double, bool, std::vector<StageReference>& out) const {
  for (auto& stage : out) stage = point_;
}

StageReference FixedPointWindow::at(double, bool) const { return point_; }

FixedPlanWindow::FixedPlanWindow(Reference reference) : reference_(std::move(reference)) {
  if (reference_.samples.size() < 2) throw InputError("reference '" + reference_.name + "': needs at least 2 samples");
}

StageReference FixedPlanWindow::at(double t_s, bool feedforward) const {
  const auto& samples = reference_.samples;
  const ReferenceSample *a, *b;
  double fraction;
  double t = std::max(0.0, t_s);
  if (reference_.periodic) t = std::fmod(t, reference_.duration_s);
  if (!reference_.periodic && t >= samples.back().t_s) {
    a = b = &samples.back();
    fraction = 0.0;
  } else if (reference_.periodic && t >= samples.back().t_s) {
    // Between the last sample and the first one's return at t = period.
    a = &samples.back();
    b = &samples.front();
    fraction = (t - a->t_s) / (reference_.duration_s - a->t_s);
  } else {
    // Uniform steps make the index a division; the search only corrects round-off.
    std::size_t i = std::min(samples.size() - 2, static_cast<std::size_t>(t / reference_.sample_step_s));
    while (i > 0 && samples[i].t_s > t) --i;
    while (i + 2 < samples.size() && samples[i + 1].t_s <= t) ++i;
    a = &samples[i];
    b = &samples[i + 1];
    fraction = (t - a->t_s) / (b->t_s - a->t_s);
  }
  StageReference stage;
  stage.p_N_m = a->p_N_m + fraction * (b->p_N_m - a->p_N_m);
  stage.v_N_mps = a->v_N_mps + fraction * (b->v_N_mps - a->v_N_mps);
  stage.q_NB = a->q_NB.slerp(fraction, b->q_NB);
  if (feedforward) {
    stage.u(0) = a->thrust_mps2 + fraction * (b->thrust_mps2 - a->thrust_mps2);
    stage.u.tail<3>() = a->rate_B_radps + fraction * (b->rate_B_radps - a->rate_B_radps);
  }
  return stage;
}

void FixedPlanWindow::fill(double t_s, double step_s, bool feedforward, std::vector<StageReference>& out) const {
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = at(t_s + k * step_s, feedforward);
}

}  // namespace coni::mpc
