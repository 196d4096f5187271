#pragma once
// A random point of the relative model for the Jacobian and fast-kernel tests: a state, an
// input and a frame motion of flight-like size; half of them carry a rotor drag.
#include <random>

#include "coni/common/rotation.hpp"
#include "coni/mpc/relative_model.hpp"

namespace coni::test {

struct ModelProblem {
  mpc::StateVector x;
  mpc::InputVector u;
  mpc::FrameMotion frame;
};

inline ModelProblem randomProblem(std::mt19937_64& engine) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  auto vector3 = [&](double scale) -> Eigen::Vector3d { return Eigen::Vector3d(uniform(engine), uniform(engine), uniform(engine)) * scale; };
  mpc::RelativeState state;
  state.p_N_m = vector3(3.0);
  state.v_N_mps = vector3(2.0);
  state.q_NB = quaternionFromRotationVector(vector3(2.0));
  ModelProblem p;
  p.x = state.toVector();
  p.u = mpc::InputVector(9.81 + 5.0 * uniform(engine), 2.0 * uniform(engine), 2.0 * uniform(engine), 2.0 * uniform(engine));
  p.frame.specific_force_N_mps2 = Eigen::Vector3d(0, 0, 9.81) + vector3(2.0);
  p.frame.rate_N_radps = vector3(1.5);
  p.frame.angular_accel_N_radps2 = vector3(1.0);
  // Half the problems carry the rotor drag the onboard controller adds (k up to 1 1/s).
  const Eigen::Quaterniond drag_attitude = quaternionFromRotationVector(vector3(1.0));
  const Eigen::Vector3d k_B = vector3(0.5) + Eigen::Vector3d::Constant(0.5);
  if (uniform(engine) > 0.0) p.frame.drag_N_per_s = mpc::rotorDragInN(drag_attitude, k_B);
  return p;
}

}  // namespace coni::test
