#include "coni/sim/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/rotation.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "flight_stages.hpp"

namespace coni::sim {

const char* flightOutcomeName(FlightOutcome outcome) {
  switch (outcome) {
    case FlightOutcome::kCompleted: return "completed";
    case FlightOutcome::kLanded: return "landed";
    case FlightOutcome::kNoTouchdown: return "no-touchdown";
    case FlightOutcome::kHardLanding: return "hard-landing";
    case FlightOutcome::kGroundStrike: return "ground-strike";
    case FlightOutcome::kCollision: return "collision";
    case FlightOutcome::kDiverged: return "diverged";
  }
  return "unknown";
}

void FlightOptions::visit(ConfigVisitor& v) {
  v.field("duration_s", duration_s, "simulated time (s), at least one control period", Range::openLow(0.0, 3600.0));
  v.field("control_period_s", control_period_s, "the controller's period (s), a whole number of simulation steps",
          Range::openLow(0.0, 0.1));
  v.field("stop_at_touchdown", stop_at_touchdown, "the flight ends at its touchdown (a reference that ends on the pad)");
  v.field("keep_log", keep_log, "keep every step's log row");
  v.field("pad_radius_m", pad_radius_m, "a touchdown within this of N's origin is on the pad (without a landing target)",
          Range::openLow(0.0, 10.0));
  v.field("touchdown_max_speed_mps", touchdown_max_speed_mps, "a touchdown faster than this is a hard landing",
          Range::openLow(0.0, 10.0));
  v.field("divergence_error_m", divergence_error_m, "diverged: e_true beyond the start's error plus this",
          Range::openLow(0.0, 100.0));
  v.field("fallback_failure_fraction", fallback_failure_fraction, "diverged: more than this fraction of the steps fell back",
          Range::openLow(0.0, 1.0));
  v.field("recovery_band_m", recovery_band_m, "recovered: e_true back within this of its mean before the first fault");
  v.field("recovery_hold_s", recovery_hold_s, "recovered: ... and staying there this long");
}

void FlightOptions::validate(double step_s) const {
  validateConfig(*this);  // the declared ranges; below, the rules with the simulation step
  requireField(control_period_s >= step_s, "control_period_s", "at least the simulation step step_s = " + formatNumber(step_s),
               control_period_s);
  const double period_steps = control_period_s / step_s;
  requireField(std::abs(period_steps - std::round(period_steps)) < 1e-9, "control_period_s", "a whole number of simulation steps",
               control_period_s);
  requireField(duration_s >= control_period_s, "duration_s", "at least one control period", duration_s);
  requireField(duration_s / step_s <= kMaxWorldSteps, "duration_s",
               "at most " + formatNumber(kMaxWorldSteps) + " simulation steps (duration / step_s)", duration_s / step_s);
}

double meanCommandDelay_s(const DelayConfig& delay) {
  double mean = delay.transport_s;
  if (delay.computation_enabled) mean += std::clamp(delay.computation_mean_s, delay.computation_min_s, delay.computation_max_s);
  return mean;
}

FlightResult flyPaperLoop(SimulatorConfig simulator_config, const mpc::ReferenceWindow& window, const FlightOptions& options) {
  return fly(std::move(simulator_config), onboard::OnboardConfig::paperLoop(), window, options);
}

namespace {

double microsecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

// The stages: the inputs checked, the start resolved, then each control step the controller
// fed and stepped, its figures accumulated, the step logged and judged; the end judged and the
// metrics closed (flight_stages.hpp).
FlightResult fly(SimulatorConfig simulator_config, const onboard::OnboardConfig& onboard_config,
                 const mpc::ReferenceWindow& window, const FlightOptions& options) {
  validateConfig(simulator_config);
  validateConfig(onboard_config);
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(onboard_config, simulator_config.vehicle);
  const mpc::ControllerConfig controller_config = onboard::mpcOnVehicle(onboard_config, modelled);
  options.validate(simulator_config.step_s);

  FlightResult result;
  FlightMetrics& m = result.metrics;
  m.start_N_m = detail::resolveStart(simulator_config, window);
  Simulator simulator(simulator_config, options.duration_s);
  onboard::OnboardController controller(onboard_config, modelled, meanCommandDelay_s(simulator_config.delay));
  simulator.keepImuSamples(controller.usesImuSamples());
  EstimatorMetrics& em = m.estimator;
  em.enabled = onboard_config.estimator.enabled;
  em.forward_delay_s = em.enabled ? controller.forwardDelay_s() : 0.0;
  const FaultSchedule& faults = simulator.faults();
  m.faults.any = faults.any();
  m.faults.first_start_s = faults.firstStart_s();
  m.faults.last_end_s = faults.lastEnd_s();

  const long steps = std::lround(options.duration_s / options.control_period_s);
  detail::FlightAccumulator accumulator(options, controller_config, m, steps);
  detail::FlightJudge judge(options, simulator_config.contact, m);
  if (options.keep_log) result.log.reserve(steps);
  for (long i = 0; i < steps; ++i) {
    const double t = simulator.time_s();
    const mpc::RelativeState truth = simulator.trueRelativeState();
    const auto input_start = std::chrono::steady_clock::now();
    for (const RelativeMeasurement& arrived : simulator.pollMeasurements()) {
      controller.addMeasurement(arrived.stamp_s, arrived.arrival_s, arrived.state);
      em.outliers_arrived += em.enabled && arrived.outlier;
    }
    if (controller.usesImuSamples())
      for (const ImuSample& sample : simulator.pollImuSamples()) {
        mpc::FrameMotion raw;
        raw.specific_force_N_mps2 = sample.specific_force_mps2;
        raw.rate_N_radps = sample.rate_radps;
        raw.angular_accel_N_radps2.setZero();
        controller.addImu(sample.stamp_s, sample.arrival_s, raw);
      }
    const double input_time_us = microsecondsSince(input_start);
    const RelativeMeasurement& measurement = simulator.newestMeasurement();
    const mpc::FrameMotion filtered_imu = simulator.imu().filtered();

    onboard::OnboardStepInfo step;
    const auto step_start = std::chrono::steady_clock::now();
    const mpc::Command command = controller.step(t, measurement.state, filtered_imu, window, step);
    const double step_time_us = microsecondsSince(step_start);
    const mpc::RelativeState& estimate = step.x0;
    const std::vector<mpc::StageReference>& references = controller.references();
    em.estimator_steps += step.from_estimator;
    if (step.from_estimator) em.specific_force_bias_N_mps2 = step.specific_force_bias_N_mps2;
    // e (the paper's: the newest measurement) and e_true against the reference now; e_x0 on
    // what the MPC ran on, against its window (FlightMetrics).
    const mpc::StageReference reference_now =
        step.state_time_s == t ? references[0] : window.at(t, controller_config.feedforward);
    detail::StepFigures figures;
    figures.t_s = t;
    figures.true_error_m = (truth.p_N_m - reference_now.p_N_m).norm();
    figures.error_m = (measurement.state.p_N_m - reference_now.p_N_m).norm();
    figures.x0_error_m = (estimate.p_N_m - references[0].p_N_m).norm();
    figures.measured = simulator.measurementArrived();
    figures.solve = &step.solve;
    figures.input_time_us = input_time_us;
    figures.step_time_us = step_time_us;
    const unsigned active = simulator.activeFaults();
    figures.fault_active = active != 0;
    figures.command = &command;
    simulator.submit(command);
    figures.command_delay_s = simulator.lastCommandDelay_s();
    accumulator.add(figures);
    if (options.keep_log)
      result.log.push_back({t, simulator.target(), simulator.quadrotor(), truth, estimate, measurement.state.p_N_m, step.frame,
                            reference_now, command, step.solve, figures.error_m, figures.true_error_m, figures.x0_error_m,
                            input_time_us, step_time_us, step.from_estimator ? step.state_time_s : measurement.stamp_s, active,
                            simulator.quadrotor().contact_force_N, simulator.wind_W_mps(), simulator.lastCommandDelay_s()});
    if (options.keep_log) logEstimatorBias(step, controller.config(), result.log.back());
    // The flight's end, judged on the truth at this step (the step is counted and logged).
    if (!judge.keepFlying(t, truth, figures.true_error_m)) break;
    simulator.advance(options.control_period_s);
  }
  const double end_t = simulator.time_s();
  if (const estimation::EstimatorCounts* counts = controller.estimatorCounts()) em.counts = *counts;
  judge.finish(end_t, simulator.trueRelativeState());
  accumulator.finish(end_t);
  return result;
}

}  // namespace coni::sim
