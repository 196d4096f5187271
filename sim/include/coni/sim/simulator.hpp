#pragma once
// The world-frame simulation: the target and the quadrotor integrated independently in W
// the target IMU and the relative estimate derived from them. It never uses the relative
// model, so that it can test it.
#include <cstdint>
#include <deque>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/sim/effects.hpp"
#include "coni/sim/faults.hpp"
#include "coni/sim/quadrotor.hpp"
#include "coni/sim/relative_estimate.hpp"
#include "coni/sim/target_imu.hpp"
#include "coni/sim/target_motion.hpp"

namespace coni::sim {

struct SimulatorConfig {
  std::uint64_t seed = 1;                    // every random draw of a run follows from it
  double step_s = 0.001;                     // world integration step (RK4) and rate-loop period
  bool start_from_reference = true;          // fly(): start on the reference's first state; false: at the initial_* below
  Eigen::Vector3d start_offset_N_m = Eigen::Vector3d::Zero();       // added to the start: a start away from the reference
  Eigen::Vector3d initial_position_N_m{-1.0, 0.0, 2.0};  // quadrotor start, relative to the target
  Eigen::Vector3d initial_velocity_N_mps = Eigen::Vector3d::Zero();  // its dp/dt in N
  Eigen::Vector3d initial_rotation_N_rad = Eigen::Vector3d::Zero();  // rotation vector of its q_NB, |.| <= pi
  MotionConfig motion;
  // The vehicle flown (YAML key `vehicle`: a shipped name or a vehicle YAML's path, read into
  // `vehicle` when the key is read); how the truth differs from it is `mismatch`.
  std::string vehicle_source = vehicles::kDefaultVehicle;
  vehicles::VehicleDescription vehicle;
  QuadrotorConfig quadrotor;
  ImuConfig imu;
  LocalisationConfig localisation;
  WindConfig wind;
  MismatchConfig mismatch;
  RateGyroConfig rate_gyro;
  DelayConfig delay;
  GroundEffectConfig ground_effect;
  ContactConfig contact;
  FaultsConfig faults;
  void visit(ConfigVisitor& v);
  void validate() const;
  QuadrotorEffects effects() const { return {mismatch, rate_gyro, ground_effect, contact}; }
};

// The world steps that `seconds` of simulation would take are refused beyond this budget
// (1e8 steps: 28 hours at the default 1 ms step, minutes of CPU).
inline constexpr double kMaxWorldSteps = 1e8;

class Simulator {
 public:
  // Throws InputError for an invalid config. Faults drawn at a rate are drawn over [0, horizon_s].
  explicit Simulator(const SimulatorConfig& config, double horizon_s = 3600.0);
  // Applies `command` now and holds it for duration_s (a whole number of steps).
  void advance(const mpc::Command& command, double duration_s);
  // The controller's command computed now: it applies after the configured computation and
  // transport delay (0 without them), rounded to the nearest step.
  void submit(const mpc::Command& command);
  // Runs duration_s on, applying submitted commands when their time comes.
  void advance(double duration_s);

  // Puts the quadrotor at `relative` to the target now (Quadrotor::reset) and drops the
  // commands on their way, hover applied: a body held in place from outside the simulation
  // (the vehicle simulator's pilot, docs/vehicle-sim.md). The sensors and the world go on.
  void placeQuadrotor(const mpc::RelativeState& relative);

  double time_s() const { return step_count_ * config_.step_s; }
  const TargetState& target() const { return target_; }
  const QuadrotorState& quadrotor() const { return quadrotor_.state(); }
  mpc::RelativeState trueRelativeState() const { return relativeStateFromWorld(target_, quadrotor_.state()); }
  // The paper's estimate: draws fresh estimate noise (rate_hz 0 only; call once per control step).
  mpc::RelativeState estimatedRelativeState() { return localisation_.estimate(time_s(), trueRelativeState()); }
  // The relative measurements that have arrived by now since the last call, oldest first
  // (with rate_hz 0, the one taken now, unless dropped). Call once per control step.
  const std::vector<RelativeMeasurement>& pollMeasurements();
  // The newest measurement that has arrived (by stamp); before any: the truth at t = 0.
  const RelativeMeasurement& newestMeasurement() const { return newest_; }
  // Whether any measurement has arrived yet (the start's counts): before one, newestMeasurement()
  // is the simulator's stand-in, not an estimate, and a flight's e is not taken on it.
  bool measurementArrived() const { return measurement_arrived_; }
  // Raw target IMU samples that have arrived since the last call (kept only after keepImuSamples(true)).
  void keepImuSamples(bool keep) { keep_imu_samples_ = keep; }
  std::vector<ImuSample> pollImuSamples();
  const TargetImu& imu() const { return imu_; }
  const TargetMotion& motion() const { return motion_; }
  const SimulatorConfig& config() const { return config_; }
  unsigned activeFaults() const { return faults_.any() ? faults_.activeMask(time_s()) : 0u; }
  const FaultSchedule& faults() const { return faults_; }
  const Eigen::Vector3d& wind_W_mps() const { return wind_W_mps_; }
  const mpc::Command& appliedCommand() const { return applied_; }
  double lastCommandDelay_s() const { return last_delay_s_; }

 private:
  void worldStep();
  SimulatorConfig config_;
  TargetMotion motion_;
  TargetState target_;
  Quadrotor quadrotor_;
  TargetImu imu_;
  SimulatedLocalisation localisation_;
  FaultSchedule faults_;
  long step_count_ = 0;
  long imu_period_steps_;
  long estimate_period_steps_ = 0;  // 0: the paper's estimate at each control step
  GaussMarkov3 gusts_;
  Eigen::Vector3d wind_W_mps_ = Eigen::Vector3d::Zero();
  RandomStream delay_draws_;
  mpc::Command applied_;
  double last_delay_s_ = 0.0;
  std::deque<std::pair<long, mpc::Command>> pending_commands_;  // (the step it applies at, the command)
  std::deque<RelativeMeasurement> in_flight_;
  std::vector<RelativeMeasurement> arrived_;
  RelativeMeasurement newest_;
  bool measurement_arrived_ = false;
  bool keep_imu_samples_ = false;
  // Of the config, for every world step: taken once (it never changes).
  bool wind_ = false, deck_effects_ = false;
  std::deque<ImuSample> imu_in_flight_;
};

}  // namespace coni::sim
