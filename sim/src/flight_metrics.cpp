// The figures of a flight (sim::fly's accumulator): e, e_true and e_x0, the onboard cost, the
// solver's statuses, and the recovery from faults.
#include <algorithm>
#include <cmath>
#include <limits>

#include "flight_stages.hpp"

namespace coni::sim::detail {
namespace {

Spread spreadOf(std::vector<double>& values) {
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  return {values[values.size() / 2], values[std::min(values.size() - 1, static_cast<std::size_t>(0.99 * values.size()))],
          values.back()};
}

// max |u - clamp(u, lower, upper)|: how far a command lies outside the controller's bounds.
double boundExcess(const mpc::Command& c, const mpc::ControllerConfig& config) {
  const mpc::InputVector u = c.toVector(), lo = config.lowerBound(), hi = config.upperBound();
  double excess = 0.0;
  for (int i = 0; i < u.size(); ++i) excess = std::max({excess, lo(i) - u(i), u(i) - hi(i)});
  return excess;
}

}  // namespace

FlightAccumulator::FlightAccumulator(const FlightOptions& options, const mpc::ControllerConfig& controller, FlightMetrics& metrics,
                                     long steps)
    : options_(options), controller_(controller), m_(metrics) {
  for (std::vector<double>* v : {&solver_us_, &preparation_us_, &feedback_us_, &input_us_, &step_us_, &period_us_}) v->reserve(steps);
  if (m_.faults.any) true_errors_.reserve(steps), step_times_.reserve(steps);
}

void FlightAccumulator::add(const StepFigures& s) {
  ++m_.steps;
  // e only on a measurement: before the first one arrives the MPC flies on a stand-in.
  if (std::isfinite(s.error_m) && s.measured) {
    ++m_.estimate_steps;
    m_.mean_error_m += s.error_m;
    m_.max_error_m = std::max(m_.max_error_m, s.error_m);
    // The belief on the same steps, so that the two means compare (a NaN x0 counts as its max).
    const double belief = std::isfinite(s.x0_error_m) ? s.x0_error_m : std::numeric_limits<double>::infinity();
    m_.mean_x0_error_m += belief;
    m_.max_x0_error_m = std::max(m_.max_x0_error_m, belief);
  }
  m_.mean_true_error_m += s.true_error_m;
  m_.max_true_error_m = std::max(m_.max_true_error_m, s.true_error_m);
  solver_us_.push_back(s.solve->time_us);
  preparation_us_.push_back(s.solve->preparation_time_us);
  feedback_us_.push_back(s.solve->feedback_time_us);
  input_us_.push_back(s.input_time_us);
  step_us_.push_back(s.step_time_us);
  period_us_.push_back(s.input_time_us + s.step_time_us);
  ++m_.status_counts[static_cast<int>(s.solve->status)];
  m_.fallbacks += s.solve->fallback;
  FaultRecovery& fr = m_.faults;
  if (fr.any) {
    true_errors_.push_back(s.true_error_m);
    step_times_.push_back(s.t_s);
    fr.fault_steps += s.fault_active;
    fr.commands_finite = fr.commands_finite && s.command->toVector().allFinite();
    fr.max_command_deviation = std::max(fr.max_command_deviation, boundExcess(*s.command, controller_));
  }
  m_.mean_command_delay_s += s.command_delay_s;
}

void FlightAccumulator::finish(double end_t) {
  FlightMetrics& m = m_;
  if (m.steps > 0) {
    if (m.estimate_steps > 0) {
      m.mean_error_m /= m.estimate_steps;
      m.mean_x0_error_m /= m.estimate_steps;
    } else {
      m.mean_error_m = m.max_error_m = m.mean_x0_error_m = m.max_x0_error_m = std::numeric_limits<double>::quiet_NaN();
    }
    m.mean_true_error_m /= m.steps;
    m.mean_command_delay_s /= m.steps;
    const Spread solver = spreadOf(solver_us_);
    m.solver_time_median_us = solver.median;
    m.solver_time_p99_us = solver.p99;
    m.solver_time_max_us = solver.max;
    m.solver_preparation_us = spreadOf(preparation_us_);
    m.solver_feedback_us = spreadOf(feedback_us_);
    m.cost = {spreadOf(input_us_), spreadOf(step_us_), spreadOf(period_us_)};
  }
  FaultRecovery& fr = m.faults;
  if (!fr.any) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
  int count = 0;
  fr.worst_true_error_m = 0.0;
  for (std::size_t k = 0; k < true_errors_.size(); ++k) {
    if (step_times_[k] >= fr.first_start_s - 1.0 && step_times_[k] < fr.first_start_s) sum += true_errors_[k], ++count;
    if (step_times_[k] >= fr.first_start_s) fr.worst_true_error_m = std::max(fr.worst_true_error_m, true_errors_[k]);
  }
  fr.nominal_true_error_m = count > 0 && fr.first_start_s >= 1.0 ? sum / count : nan;
  fr.recovery_s = nan;
  if (!std::isfinite(fr.nominal_true_error_m) || !flightSucceeded(m.outcome.outcome)) return;
  // The first time after the last fault from which e_true stays in the band for the hold time.
  const double band = fr.nominal_true_error_m + options_.recovery_band_m;
  double candidate = nan;
  for (std::size_t k = 0; k < true_errors_.size(); ++k) {
    if (step_times_[k] < fr.last_end_s) continue;
    if (true_errors_[k] > band) candidate = nan;
    else if (std::isnan(candidate)) candidate = step_times_[k];
    if (!std::isnan(candidate) && step_times_[k] - candidate >= options_.recovery_hold_s) break;
  }
  if (!std::isnan(candidate) && end_t - candidate >= options_.recovery_hold_s) fr.recovery_s = std::max(0.0, candidate - fr.last_end_s);
}

}  // namespace coni::sim::detail
