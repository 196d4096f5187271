#pragma once
// The reference over the horizon, at t + k dt for k = 0..N: the paper's fixed-point scheme
// (one full state at every node) and fixed-plan scheme (a reference file, interpolated).
#include <vector>

#include "coni/common/reference.hpp"
#include "coni/mpc/ocp.hpp"

namespace coni::mpc {

class ReferenceWindow {
 public:
  virtual ~ReferenceWindow() = default;
  // Fills out[k] for k = 0..out.size()-1 at t_s + k step_s. With `feedforward` the input
  // reference is the flatness T, w; otherwise hover. Allocates nothing.
  virtual void fill(double t_s, double step_s, bool feedforward, std::vector<StageReference>& out) const = 0;
  virtual StageReference at(double t_s, bool feedforward) const = 0;
};

// Hover at a point of N, level, with a yaw (the paper: x(k) = [(-r, 0, z), 0, (1, 0, 0, 0), ...]).
class FixedPointWindow final : public ReferenceWindow {
 public:
  explicit FixedPointWindow(const Eigen::Vector3d& p_N_m, double yaw_rad = 0.0);
  void fill(double t_s, double step_s, bool feedforward, std::vector<StageReference>& out) const override;
  StageReference at(double t_s, bool feedforward) const override;

 private:
  StageReference point_;
};

// A reference file sampled at any time: linear interpolation (slerp for q), wrapping when
// periodic, holding the last sample after the end.
class FixedPlanWindow final : public ReferenceWindow {
 public:
  explicit FixedPlanWindow(Reference reference);  // throws InputError for fewer than 2 samples
  void fill(double t_s, double step_s, bool feedforward, std::vector<StageReference>& out) const override;
  StageReference at(double t_s, bool feedforward) const override;
  const Reference& reference() const { return reference_; }

 private:
  Reference reference_;
};

}  // namespace coni::mpc
