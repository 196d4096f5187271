#pragma once
// A flight for the estimator tests: the world-frame simulator, flown by a smooth feedback
// driver on the truth (so the commands are smooth and do not depend on the estimator), with
// a relative-localisation model of our own: rate, latency, white and time-correlated noise,
// outliers and a dropout. The estimator is fed as the closed loop will feed it
// (docs/estimator.md): every IMU sample, every measurement on arrival, every command with
// the time it applies; and asked once per control step.
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "coni/common/random.hpp"
#include "coni/common/rotation.hpp"
#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::estimation::testing {

inline constexpr double kImuPeriod_s = 0.005;      // the simulator's IMU at 200 Hz
inline constexpr double kControlPeriod_s = 0.01;   // 100 Hz

struct LocalisationModel {
  double rate_hz = 50.0;
  double latency_s = 0.05;                 // a whole number of IMU periods
  double position_sigma_m = 0.0;           // white, per axis
  double velocity_sigma_mps = 0.0;
  double attitude_sigma_rad = 0.0;
  double correlated_sigma_m = 0.0;         // first-order Gauss-Markov on p, per axis
  double correlation_time_s = 0.3;
  std::vector<double> outlier_stamps_s;    // these measurements are off by outlier_offset_N_m
  Eigen::Vector3d outlier_offset_N_m{2.0, 0.0, 0.0};
  double dropout_from_s = -1.0, dropout_to_s = -1.0;  // no measurement stamped in [from, to)
  bool has_velocity = true;
};

// The estimator as docs/estimator.md measured it: on an exact rate loop in still air, so with
// the process noise of such a flight (white rate 0.03, bias walk 0.05, the bias started at 0.3
// m/s^2) and no W-fixed bias, where the defaults are tuned for the realistic flight's (the
// estimator's header). A test that wants another sets it.
inline EstimatorConfig measuredEstimator() {
  EstimatorConfig config;
  config.rate_noise_radps_rthz = 0.03;
  config.bias_walk_mps3_rthz = 0.05;
  config.initial_bias_sigma_mps2 = 0.3;
  config.estimate_world_bias = false;
  return config;
}

struct FlightSetup {
  sim::SimulatorConfig simulator;
  LocalisationModel localisation;
  EstimatorConfig estimator = measuredEstimator();
  double forward_delay_s = 0.0;  // the estimator's inputs beside its config
  Eigen::Vector3d rotor_drag_B_per_s = Eigen::Vector3d::Zero();
  double duration_s = 4.0;
  double command_delay_s = 0.0;  // the simulator applies a command this long after it is computed; the estimator knows
  std::uint64_t seed = 1;
  // Called on each IMU sample before the estimator sees it (a bias, a NaN).
  std::function<void(double t_s, mpc::FrameMotion& imu)> tamper_imu;
  // Called on each command as the estimator is told of it (a thrust-scale error, an Inf).
  std::function<void(double t_s, mpc::Command& command)> tamper_command;
  // Called at each control step with the estimator, to inject anything else.
  std::function<void(double t_s, RelativeStateEstimator& estimator)> each_step;
};

struct FlightSample {
  double t_s;                  // the control step
  EstimatorOutput output;      // asked at t_s
  mpc::RelativeState truth;    // at output.t_s
  mpc::RelativeState raw;      // the newest measurement that had arrived at t_s
  double raw_stamp_s = 0.0;    // the time it describes
  mpc::RelativeState truth_now;  // at t_s: what the raw measurement is compared with
  mpc::Command told;           // the command the estimator was told at t_s
  Eigen::Quaterniond q_WN = Eigen::Quaterniond::Identity();  // the target's attitude at output.t_s
  bool have_raw = false;
};

// The reference the driver holds: a slow Lissajous around (-1, 0, 2) in N, with its rates.
inline void driverReference(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a) {
  p = {-1.0 + 0.4 * std::sin(1.2 * t), 0.4 * std::sin(0.9 * t), 2.0 + 0.2 * std::sin(1.5 * t)};
  v = {0.48 * std::cos(1.2 * t), 0.36 * std::cos(0.9 * t), 0.3 * std::cos(1.5 * t)};
  a = {-0.576 * std::sin(1.2 * t), -0.324 * std::sin(0.9 * t), -0.45 * std::sin(1.5 * t)};
}

// PD on the true relative state through the relative model's inverse: the thrust vector that
// gives the wanted v_dot, the body turned toward it while turning with N.
inline mpc::Command driverCommand(double t, const mpc::RelativeState& x, const mpc::FrameMotion& frame) {
  Eigen::Vector3d p_ref, v_ref, a_ref;
  driverReference(t, p_ref, v_ref, a_ref);
  const Eigen::Vector3d& omega = frame.rate_N_radps;
  const Eigen::Vector3d a_want = a_ref + 4.0 * (p_ref - x.p_N_m) + 3.0 * (v_ref - x.v_N_mps);
  const Eigen::Vector3d thrust_N = a_want + frame.angular_accel_N_radps2.cross(x.p_N_m) + 2.0 * omega.cross(x.v_N_mps) +
                                   omega.cross(omega.cross(x.p_N_m)) + frame.specific_force_N_mps2;
  mpc::Command command;
  command.thrust_mps2 = std::clamp(thrust_N.norm(), 2.0, 20.0);
  const Eigen::Vector3d z_now = x.q_NB * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d rate_N = 6.0 * z_now.cross(thrust_N.normalized()) + omega;
  command.rate_B_radps = (x.q_NB.conjugate() * rate_N).cwiseMax(-3.0).cwiseMin(3.0);
  return command;
}

inline std::vector<FlightSample> fly(const FlightSetup& setup) {
  sim::SimulatorConfig config = setup.simulator;
  Eigen::Vector3d p0, v0, a0;
  driverReference(0.0, p0, v0, a0);
  config.initial_position_N_m = p0;
  config.initial_velocity_N_mps = v0;
  config.imu.filter_window = 1;  // the estimator takes the raw samples
  config.localisation.position_m = config.localisation.velocity_mps = config.localisation.attitude_rad = 0.0;
  config.localisation.latency_s = 0.0;
  sim::Simulator simulator(config);
  RelativeStateEstimator estimator(setup.estimator, setup.forward_delay_s, setup.rotor_drag_B_per_s);

  const LocalisationModel& loc = setup.localisation;
  RandomStream white_p(deriveSeed(setup.seed, sim::seed_streams::kHarnessPositionNoise)), white_v(deriveSeed(setup.seed, sim::seed_streams::kHarnessVelocityNoise)),
      white_q(deriveSeed(setup.seed, sim::seed_streams::kHarnessAttitudeNoise)), correlated(deriveSeed(setup.seed, sim::seed_streams::kHarnessCorrelatedNoise));
  const long ticks = std::lround(setup.duration_s / kImuPeriod_s);
  const long per_control = std::lround(kControlPeriod_s / kImuPeriod_s);
  const long latency_ticks = std::lround(loc.latency_s / kImuPeriod_s);
  const long per_measurement = std::lround(1.0 / (loc.rate_hz * kImuPeriod_s));
  const long delay_ticks = std::lround(setup.command_delay_s / kImuPeriod_s);
  std::vector<mpc::RelativeState> truth(ticks + 1);
  std::vector<mpc::Command> computed(ticks + 1);  // by the tick it was computed at
  std::vector<FlightSample> samples;
  Eigen::Vector3d colour = Eigen::Vector3d::Zero();
  const double decay = std::exp(-1.0 / (loc.rate_hz * loc.correlation_time_s));
  mpc::RelativeState raw;
  double raw_stamp = 0.0;
  bool have_raw = false;
  mpc::Command applied;  // what the simulator holds
  for (long i = 0; i <= ticks; ++i) {
    const double t = i * kImuPeriod_s;
    truth[i] = simulator.trueRelativeState();
    mpc::FrameMotion imu = simulator.imu().raw();
    if (setup.tamper_imu) setup.tamper_imu(t, imu);
    estimator.addImu(t, imu);
    // The measurement stamped latency ago arrives now.
    const long stamp_tick = i - latency_ticks;
    if (stamp_tick >= 0 && stamp_tick % per_measurement == 0) {
      const double stamp = stamp_tick * kImuPeriod_s;
      colour = decay * colour + correlated.gaussian3(loc.correlated_sigma_m * std::sqrt(1.0 - decay * decay));
      mpc::RelativeState m = truth[stamp_tick];
      m.p_N_m += white_p.gaussian3(loc.position_sigma_m) + colour;
      m.v_N_mps += white_v.gaussian3(loc.velocity_sigma_mps);
      m.q_NB = (m.q_NB * quaternionFromRotationVector(white_q.gaussian3(loc.attitude_sigma_rad))).normalized();
      for (double outlier : loc.outlier_stamps_s)
        if (std::abs(outlier - stamp) < 1e-9) m.p_N_m += loc.outlier_offset_N_m;
      if (!(stamp >= loc.dropout_from_s && stamp < loc.dropout_to_s)) {
        estimator.addMeasurement(stamp, m, loc.has_velocity);
        raw = m;
        raw_stamp = stamp;
        have_raw = true;
      }
    }
    if (i % per_control == 0) {
      computed[i] = driverCommand(t, truth[i], simulator.motion().at(t).exactImu());
      mpc::Command told = computed[i];
      if (setup.tamper_command) setup.tamper_command(t, told);
      estimator.addCommand(t + setup.command_delay_s, told);
      if (i >= delay_ticks) applied = computed[i - delay_ticks];
      if (setup.each_step) setup.each_step(t, estimator);
      FlightSample sample;
      sample.t_s = t;
      sample.output = estimator.estimate(t);
      sample.raw = raw;
      sample.raw_stamp_s = raw_stamp;
      sample.have_raw = have_raw;
      sample.told = told;
      samples.push_back(sample);
    }
    if (i < ticks) simulator.advance(applied, kImuPeriod_s);
  }
  // The truth at each output's time (a whole number of ticks when nothing is stale).
  std::vector<FlightSample> kept;
  for (FlightSample& s : samples) {
    const long k = std::lround(s.output.t_s / kImuPeriod_s);
    if (k > ticks) continue;
    s.truth = truth[k];
    s.truth_now = truth[std::lround(s.t_s / kImuPeriod_s)];
    s.q_WN = simulator.motion().at(s.output.t_s).q_WN;
    kept.push_back(s);
  }
  return kept;
}

inline double rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return values.empty() ? 0.0 : std::sqrt(sum / values.size());
}

struct Errors {
  std::vector<double> estimate_p, raw_p, estimate_v, raw_v;
};

// Errors from `after_s` on: the estimate against the truth at its time, the newest raw
// measurement against the truth now.
inline Errors errorsAfter(const std::vector<FlightSample>& samples, double after_s) {
  Errors e;
  for (const FlightSample& s : samples) {
    if (s.t_s < after_s || !s.have_raw) continue;
    e.estimate_p.push_back((s.output.state.p_N_m - s.truth.p_N_m).norm());
    e.estimate_v.push_back((s.output.state.v_N_mps - s.truth.v_N_mps).norm());
    e.raw_p.push_back((s.raw.p_N_m - s.truth_now.p_N_m).norm());
    e.raw_v.push_back((s.raw.v_N_mps - s.truth_now.v_N_mps).norm());
  }
  return e;
}

inline sim::SimulatorConfig circlingTarget(const std::string& quadrotor_mode) {
  sim::SimulatorConfig config;
  config.motion.type = "circle";
  config.motion.speed_mps = 1.0;
  config.motion.yaw_rate_radps = 0.5;
  config.quadrotor.mode = quadrotor_mode;
  return config;
}

}  // namespace coni::estimation::testing
