#pragma once
// The reference windows the mission flies: the reference with its time 0 at the instant
// tracking began, and straight lines (the hold before engaging, the transfer to the start, the
// descent to the pad after a reference that does not land). The controller fills a window at its own (monotonic)
// time; these shift it to the phase's time. Neither allocates.
#include <Eigen/Core>

#include "coni/mpc/reference_window.hpp"

namespace coni::runtime {

// `inner` at t - origin_s.
class ShiftedWindow final : public mpc::ReferenceWindow {
 public:
  explicit ShiftedWindow(const mpc::ReferenceWindow& inner) : inner_(&inner) {}
  void setOrigin(double origin_s) { origin_s_ = origin_s; }
  double origin_s() const { return origin_s_; }
  void fill(double t_s, double step_s, bool feedforward, std::vector<mpc::StageReference>& out) const override {
    inner_->fill(t_s - origin_s_, step_s, feedforward, out);
  }
  mpc::StageReference at(double t_s, bool feedforward) const override { return inner_->at(t_s - origin_s_, feedforward); }

 private:
  const mpc::ReferenceWindow* inner_;
  double origin_s_ = 0.0;
};

// From `from_N_m` straight to `to_N_m` at speed_mps, level, yaw 0, from origin_s on; then held
// at `to_N_m`. The mission's hold before it engages (from = to: where the vehicle is), its
// transfer to the reference's start, and its descent to the pad (to N's origin, where the
// controller then settles the skids on the deck).
class StraightLineWindow final : public mpc::ReferenceWindow {
 public:
  explicit StraightLineWindow(double speed_mps) : speed_mps_(speed_mps) {}
  void begin(const Eigen::Vector3d& from_N_m, const Eigen::Vector3d& to_N_m, double origin_s) {
    from_N_m_ = from_N_m;
    to_N_m_ = to_N_m;
    origin_s_ = origin_s;
  }
  double duration_s() const { return (to_N_m_ - from_N_m_).norm() / speed_mps_; }
  void fill(double t_s, double step_s, bool feedforward, std::vector<mpc::StageReference>& out) const override;
  mpc::StageReference at(double t_s, bool feedforward) const override;

 private:
  double speed_mps_;
  Eigen::Vector3d from_N_m_ = Eigen::Vector3d::Zero(), to_N_m_ = Eigen::Vector3d::Zero();
  double origin_s_ = 0.0;
};

}  // namespace coni::runtime
