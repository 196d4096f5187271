#include "coni/sim/simulator.hpp"

#include <algorithm>
#include <cmath>

#include "coni/common/physics.hpp"

#include "coni/common/rotation.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::sim {
namespace {

// pi rounded up at four decimals, not pi itself: a config may write a half turn as 3.1416,
// and every config accepted so far stays accepted.
constexpr double kMaxInitialRotation_rad = 3.1416;

const SimulatorConfig& validated(const SimulatorConfig& config) {
  validateConfig(config);
  return config;
}

// The faults' schedule; a fault's error names its key as given (faults.estimate_nan.start_s).
FaultSchedule faultSchedule(const SimulatorConfig& config, double horizon_s) {
  try {
    return FaultSchedule(config.faults, horizon_s, deriveSeed(config.seed, seed_streams::kFaults));
  } catch (const InputError& error) {
    throw InputError(fieldPath(config, config.faults) + "." + error.what());
  }
}

}  // namespace

void SimulatorConfig::visit(ConfigVisitor& v) {
  v.field("seed", seed, "every random draw of a run follows from it");
  v.field("step_s", step_s, "world integration step (RK4) and rate-loop period", Range::closed(1e-4, 0.01));
  v.field("start_from_reference", start_from_reference,
          "fly: start on the reference's first state (true) or at initial_position/velocity/rotation (false)");
  v.field("start_offset_N_m", start_offset_N_m, "fly: added to the start position, a start away from the reference",
          Range::within(100.0));
  v.field("initial_position_N_m", initial_position_N_m, "quadrotor start relative to the target, in N",
          Range::within(100.0));
  v.field("initial_velocity_N_mps", initial_velocity_N_mps, "its relative velocity dp/dt in N", Range::within(30.0));
  v.field("initial_rotation_N_rad", initial_rotation_N_rad, "rotation vector of its attitude q_NB");
  v.section("motion", motion, "the target's motion in W");
  std::string vehicle_given = vehicle_source;
  v.field("vehicle", vehicle_given,
          "the vehicle flown: a shipped description (paper, realistic) or the path of a vehicle YAML (docs/vehicle-description.md)");
  if (vehicle_given != vehicle_source) {
    vehicle = vehicles::loadVehicle(vehicle_given);
    vehicle_source = vehicle_given;
  }
  v.section("quadrotor", quadrotor, "how the vehicle is flown");
  v.section("imu", imu, "the target IMU and its filter");
  v.renamed("estimate", "localisation");  // the localisation's noise, not the controller's estimator
  v.section("localisation", localisation, "the relative localisation system's measurements: rate, latency, noise, outliers, dropouts");
  v.section("wind", wind, "mean wind and gusts (off: 0)");
  v.section("mismatch", mismatch, "the true vehicle against its description, which the rate loop and the controller assume (off: 0)");
  v.section("rate_gyro", rate_gyro, "noise and bias of the quadrotor's own gyro in its rate loop (off: 0)");
  v.section("delay", delay, "computation and transport delay of the command");
  v.section("ground_effect", ground_effect, "more thrust close above the deck");
  v.section("contact", contact, "the skids and their contact with the deck plane z_N = 0");
  v.section("faults", faults, "faults injected in time windows (docs/simulator.md)");
}

void SimulatorConfig::validate() const {
  if (!(initial_rotation_N_rad.norm() <= kMaxInitialRotation_rad))
    requireField(false, fieldPath(*this, initial_rotation_N_rad), "of norm <= pi", initial_rotation_N_rad.norm());
  try {
    validateConfig(vehicle);  // loaded, not visited: checked on its own
  } catch (const InputError& error) {
    throw InputError("vehicle '" + vehicle.name + "': " + error.what());
  }
  if (quadrotor.mode != "rate-loop") {
    // What acts only through the rate loop's rotors and gyro would have no effect, yet be
    // counted (300 fault steps of a rotor loss that changes nothing): refused.
    // Named by the declarations (fieldPath), not typed here: a renamed key cannot go stale.
    const auto rateLoopOnly = [&](bool on, const auto& member, const std::string& value) {
      if (on)
        throw InputError(fieldPath(*this, member) + ": acts only in " + fieldPath(*this, quadrotor.mode) + " rate-loop (the mode is '" +
                         quadrotor.mode + "'): set " + fieldPath(*this, quadrotor.mode) + "=rate-loop or switch it off, got " + value);
    };
    rateLoopOnly(faults.rotor_loss.enabled() && faults.rotor_loss.fraction > 0.0, faults.rotor_loss,
                 "fraction " + formatNumber(faults.rotor_loss.fraction) + " for " + formatNumber(faults.rotor_loss.duration_s) + " s");
    rateLoopOnly(mismatch.thrust_curve_nonlinearity != 0.0, mismatch.thrust_curve_nonlinearity,
                 formatNumber(mismatch.thrust_curve_nonlinearity));
    rateLoopOnly(!mismatch.cog_offset_B_m.isZero(), mismatch.cog_offset_B_m, "a non-zero offset");
    rateLoopOnly(rate_gyro.noise_radps != 0.0, rate_gyro.noise_radps, formatNumber(rate_gyro.noise_radps));
    rateLoopOnly(!rate_gyro.bias_B_radps.isZero(), rate_gyro.bias_B_radps, "a non-zero bias");
  }
  auto wholeSteps = [&](double rate_hz, const double& member) {
    const double steps = 1.0 / (rate_hz * step_s);
    if (std::abs(steps - std::round(steps)) > 1e-9 || std::round(steps) < 1.0)
      throw InputError(fieldPath(*this, member) + ": the period must be a whole number of steps of " + formatNumber(step_s) + " s, got " +
                       formatNumber(rate_hz) + " Hz");
  };
  wholeSteps(imu.rate_hz, imu.rate_hz);
  if (localisation.rate_hz > 0.0) wholeSteps(localisation.rate_hz, localisation.rate_hz);
  if (contact.enabled) {
    // RK4 on the skid spring is stable and accurate while omega h stays well below its limit.
    const double omega = std::sqrt(4.0 * contact.stiffness_N_per_m / (vehicle.mass_kg * (1.0 + mismatch.mass_error)));
    if (!(omega * step_s <= 1.0))
      requireField(false, fieldPath(*this, contact.stiffness_N_per_m), "low enough that sqrt(4 k / m) step_s <= 1",
                   contact.stiffness_N_per_m);
  }
}

Simulator::Simulator(const SimulatorConfig& config, double horizon_s)
    : config_(validated(config)),
      motion_(config.motion, deriveSeed(config.seed, seed_streams::kTargetMotion)),
      target_(motion_.at(0.0)),
      quadrotor_(config.quadrotor, config.vehicle,
                 worldStateFromRelative(target_, mpc::RelativeState{config.initial_position_N_m, config.initial_velocity_N_mps,
                                                                    quaternionFromRotationVector(config.initial_rotation_N_rad)}),
                 config.effects(), deriveSeed(config.seed, seed_streams::kQuadrotor)),
      imu_(config.imu, deriveSeed(config.seed, seed_streams::kTargetImu)),
      localisation_(config.localisation, deriveSeed(config.seed, seed_streams::kRelativeEstimate)),
      faults_(faultSchedule(config, horizon_s)),
      imu_period_steps_(std::lround(1.0 / (config.imu.rate_hz * config.step_s))),
      gusts_(config.wind.gust_sigma_W_mps, config.wind.gust_time_constant_s, config.step_s, deriveSeed(config.seed, seed_streams::kWindGusts)),
      delay_draws_(deriveSeed(config.seed, seed_streams::kComputationDelay)),
      wind_(config_.wind.enabled()),
      deck_effects_(config_.contact.enabled || config_.ground_effect.enabled) {
  imu_.sample(target_, activeFaults(), config_.faults.imu_outlier.accel_mps2, config_.faults.imu_outlier.gyro_radps);
  if (config_.wind.enabled()) wind_W_mps_ = config_.wind.mean_W_mps + gusts_.value();
  applied_.thrust_mps2 = kGravity_mps2;
  newest_.state = trueRelativeState();
  if (config_.localisation.rate_hz > 0.0) {
    estimate_period_steps_ = std::lround(1.0 / (config_.localisation.rate_hz * config_.step_s));
    // As if the localisation had been running: a measurement of the start, arrived at t = 0.
    RelativeMeasurement first;
    if (localisation_.measureNow(0.0, trueRelativeState(), activeFaults(), config_.faults.estimate_outlier.magnitude_m, first)) {
      first.arrival_s = 0.0;
      newest_ = first;
      measurement_arrived_ = true;
    }
  }
}

void Simulator::advance(const mpc::Command& command, double duration_s) {
  pending_commands_.clear();
  applied_ = command;
  advance(duration_s);
}

void Simulator::submit(const mpc::Command& command) {
  double delay = config_.delay.transport_s;
  if (config_.delay.computation_enabled) {
    const DelayConfig& d = config_.delay;
    delay += std::clamp(d.computation_mean_s + delay_draws_.gaussian(d.computation_sd_s), d.computation_min_s, d.computation_max_s);
  }
  last_delay_s_ = delay;
  const long steps = std::lround(delay / config_.step_s);
  if (steps == 0) {
    pending_commands_.clear();  // a later command supersedes those still on their way
    applied_ = command;
  } else {
    pending_commands_.emplace_back(step_count_ + steps, command);
  }
}

void Simulator::placeQuadrotor(const mpc::RelativeState& relative) {
  quadrotor_.reset(worldStateFromRelative(target_, relative));
  pending_commands_.clear();
  applied_ = mpc::Command{};
  applied_.thrust_mps2 = kGravity_mps2;
}

void Simulator::advance(double duration_s) {
  const long steps = std::lround(duration_s / config_.step_s);
  for (long i = 0; i < steps; ++i) worldStep();
}

void Simulator::worldStep() {
  while (!pending_commands_.empty() && pending_commands_.front().first <= step_count_) {
    applied_ = pending_commands_.front().second;
    pending_commands_.pop_front();
  }
  const unsigned mask = activeFaults();
  Environment environment;
  if (wind_) environment.wind_W_mps = wind_W_mps_;
  if (deck_effects_) environment.deck = &target_;
  if (mask & kFaultRotorLoss) environment.rotor_factor(config_.faults.rotor_loss.rotor) = 1.0 - config_.faults.rotor_loss.fraction;
  quadrotor_.step(applied_, config_.step_s, environment);
  ++step_count_;
  target_ = motion_.at(time_s());
  if (wind_) wind_W_mps_ = config_.wind.mean_W_mps + gusts_.step();
  const unsigned now_mask = faults_.any() ? faults_.activeMask(time_s()) : 0u;
  if (step_count_ % imu_period_steps_ == 0) {
    imu_.sample(target_, now_mask, config_.faults.imu_outlier.accel_mps2, config_.faults.imu_outlier.gyro_radps);
    if (keep_imu_samples_ && imu_.sampled()) imu_in_flight_.push_back(imu_.rawSample());
  }
  if (estimate_period_steps_ > 0 && step_count_ % estimate_period_steps_ == 0) {
    RelativeMeasurement m;
    if (localisation_.measureNow(time_s(), trueRelativeState(), now_mask, config_.faults.estimate_outlier.magnitude_m, m)) {
      const double extra = (now_mask & kFaultLatencyStep) ? config_.faults.latency_step.extra_latency_s : 0.0;
      m.arrival_s = m.stamp_s + config_.localisation.latency_s + extra;
      in_flight_.push_back(m);
    }
  }
}

const std::vector<RelativeMeasurement>& Simulator::pollMeasurements() {
  arrived_.clear();
  const double now = time_s();
  const unsigned mask = activeFaults();
  if (estimate_period_steps_ == 0) {
    // The paper's estimate: taken at the control step, of the truth latency_s ago.
    const double extra = (mask & kFaultLatencyStep) ? config_.faults.latency_step.extra_latency_s : 0.0;
    RelativeMeasurement m;
    if (localisation_.measure(now, trueRelativeState(), mask, extra, config_.faults.estimate_outlier.magnitude_m, m))
      arrived_.push_back(m);
  } else {
    for (auto it = in_flight_.begin(); it != in_flight_.end();) {
      if (it->arrival_s <= now + 1e-9) {
        arrived_.push_back(*it);
        it = in_flight_.erase(it);
      } else {
        ++it;
      }
    }
    std::sort(arrived_.begin(), arrived_.end(), [](const auto& a, const auto& b) { return a.stamp_s < b.stamp_s; });
  }
  for (const RelativeMeasurement& m : arrived_)
    if (m.stamp_s >= newest_.stamp_s) newest_ = m;
  measurement_arrived_ = measurement_arrived_ || !arrived_.empty();
  return arrived_;
}

std::vector<ImuSample> Simulator::pollImuSamples() {
  std::vector<ImuSample> out;
  const double now = time_s();
  while (!imu_in_flight_.empty() && imu_in_flight_.front().arrival_s <= now + 1e-9) {
    out.push_back(imu_in_flight_.front());
    imu_in_flight_.pop_front();
  }
  return out;
}

}  // namespace coni::sim
