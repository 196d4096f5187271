#pragma once
// The relative state from the two world bodies (exact), and the noisy, possibly delayed
// estimate that the controller gets (the paper's simulated relative localisation).
#include <cstdint>
#include <deque>

#include "coni/common/config.hpp"
#include "coni/common/random.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/quadrotor.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

// p = R_NW (t_B - t_N), v = -Omega x p + R_NW (tdot_B - tdot_N), q_NB = q_NW (x) q_WB.
mpc::RelativeState relativeStateFromWorld(const TargetState& target, const QuadrotorState& quadrotor);

// World state of a quadrotor that is at `relative` from `target` (the inverse of the above).
QuadrotorState worldStateFromRelative(const TargetState& target, const mpc::RelativeState& relative);

struct EstimateNoiseConfig {
  double position_m = 0.025;    // 1 sigma per axis
  double velocity_mps = 0.025;  // 1 sigma per axis
  double attitude_rad = 0.044;  // 1 sigma per axis of the rotation vector: a rotation about a random axis
  double latency_s = 0.0;       // the estimate describes the truth this long ago
  void visit(ConfigVisitor& v);
  void validate() const;
};

class RelativeEstimator {
 public:
  RelativeEstimator(const EstimateNoiseConfig& config, std::uint64_t seed);
  // Records the truth at time t_s (call at every control step, in time order) and returns the
  // estimate: the newest recorded truth at least latency_s old, with fresh noise.
  mpc::RelativeState estimate(double t_s, const mpc::RelativeState& truth);

 private:
  EstimateNoiseConfig config_;
  RandomStream position_noise_, velocity_noise_, attitude_noise_;
  std::deque<std::pair<double, mpc::RelativeState>> history_;
};

}  // namespace coni::sim
