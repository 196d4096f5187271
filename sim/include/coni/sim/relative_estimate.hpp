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

// A slowly varying error (a first-order Gauss-Markov process per axis), as a camera or
// radio localisation's error drifts with the geometry rather than being new at each sample.
struct CorrelatedNoiseConfig {
  double position_m = 0.0;       // stationary 1 sigma per axis; 0 = off
  double velocity_mps = 0.0;
  double time_constant_s = 1.0;
  void visit(ConfigVisitor& v);  // the fields with their ranges
};

// The simulated localisation system (YAML `localisation:`): its measurements' noise,
// outliers, dropouts, rate and latency. Not the controller's estimator (`estimator:`).
struct LocalisationConfig {
  double position_m = 0.025;    // white, 1 sigma per axis
  double velocity_mps = 0.025;  // white, 1 sigma per axis
  double attitude_rad = 0.044;  // 1 sigma per axis of the rotation vector (a rotation about a random axis)
  double latency_s = 0.0;       // a measurement describes the truth this long ago
  double rate_hz = 0.0;         // 0: a fresh measurement at every control step (the paper's)
  CorrelatedNoiseConfig correlated;
  double outlier_probability = 0.0;  // per measurement
  double outlier_m = 0.5;            // an outlier's position error, random direction
  double dropout_probability = 0.0;  // per measurement: it never arrives
  void visit(ConfigVisitor& v);  // the fields with their ranges
};

// One relative measurement as a localisation system delivers it: the state it describes at
// `stamp_s`, reaching the controller at `arrival_s` (stamp + latency).
struct RelativeMeasurement {
  double stamp_s = 0.0;
  double arrival_s = 0.0;
  mpc::RelativeState state;
  bool outlier = false;  // the truth about it: an injected outlier (random or a fault)
};

// The localisation system the simulator stands in for (motion capture, vision, UWB): the noise,
// outliers and dropouts of its relative estimates; the timing is the simulator's. Not the
// controller's filter (estimation::RelativeStateEstimator).
class SimulatedLocalisation {
 public:
  SimulatedLocalisation(const LocalisationConfig& config, std::uint64_t seed);
  // The paper's estimate (rate_hz 0): records the truth at time t_s (call at every control
  // step, in time order) and returns the newest recorded truth at least latency_s +
  // extra_latency_s old, with fresh noise.
  mpc::RelativeState estimate(double t_s, const mpc::RelativeState& truth, double extra_latency_s = 0.0);
  // The same, stamped, with outliers and faults (`fault_mask`, sim/faults.hpp); false when it
  // is dropped. Draws from every stream whatever is on, so that one effect never shifts another.
  bool measure(double t_s, const mpc::RelativeState& truth, unsigned fault_mask, double extra_latency_s, double fault_outlier_m,
               RelativeMeasurement& out);
  // A measurement of `truth` taken now (rate_hz > 0): noise, outliers and faults as above.
  bool measureNow(double stamp_s, const mpc::RelativeState& truth, unsigned fault_mask, double fault_outlier_m,
                  RelativeMeasurement& out);
  const LocalisationConfig& config() const { return config_; }

 private:
  bool finish(double stamp_s, unsigned fault_mask, double fault_outlier_m, RelativeMeasurement& out);
  LocalisationConfig config_;
  RandomStream position_noise_, velocity_noise_, attitude_noise_;
  RandomStream correlated_noise_, outlier_draws_, dropout_draws_, fault_draws_;
  Eigen::Vector3d correlated_p_ = Eigen::Vector3d::Zero(), correlated_v_ = Eigen::Vector3d::Zero();
  double correlated_time_s_ = -1.0;  // of the last correlated draw; < 0: none yet
  std::deque<std::pair<double, mpc::RelativeState>> history_;
};

}  // namespace coni::sim
