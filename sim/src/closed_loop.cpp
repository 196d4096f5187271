#include "coni/sim/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>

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

void FlightOptions::validate(double step_s) const {
  requireField(control_period_s >= step_s && control_period_s <= 0.1, "control_period_s", "in [step_s, 0.1]", control_period_s);
  const double period_steps = control_period_s / step_s;
  requireField(std::abs(period_steps - std::round(period_steps)) < 1e-9, "control_period_s", "a whole number of simulation steps",
               control_period_s);
  requireField(duration_s >= control_period_s && duration_s <= 3600.0, "duration_s", "in [one control period, 3600]", duration_s);
  requireField(duration_s / step_s <= kMaxWorldSteps, "duration_s",
               "at most " + formatNumber(kMaxWorldSteps) + " simulation steps (duration / step_s)", duration_s / step_s);
  requireField(pad_radius_m > 0.0 && pad_radius_m <= 10.0, "pad_radius_m", "in (0, 10]", pad_radius_m);
  requireField(touchdown_max_speed_mps > 0.0 && touchdown_max_speed_mps <= 10.0, "touchdown_max_speed_mps", "in (0, 10]",
               touchdown_max_speed_mps);
  requireField(divergence_error_m > 0.0 && divergence_error_m <= 100.0, "divergence_error_m", "in (0, 100]", divergence_error_m);
  requireField(fallback_failure_fraction > 0.0 && fallback_failure_fraction <= 1.0, "fallback_failure_fraction", "in (0, 1]",
               fallback_failure_fraction);
}

double meanCommandDelay_s(const DelayConfig& delay) {
  double mean = delay.transport_s;
  if (delay.computation_enabled) mean += std::clamp(delay.computation_mean_s, delay.computation_min_s, delay.computation_max_s);
  return mean;
}

FlightResult flyPaperLoop(SimulatorConfig simulator_config, const mpc::ControllerConfig& mpc_config,
                          const mpc::ReferenceWindow& window, const FlightOptions& options) {
  return fly(std::move(simulator_config), onboard::OnboardConfig::paperLoop(mpc_config), window, options);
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
  simulator_config.validate();
  onboard_config.validate();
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

std::string formatFlightLog(const std::vector<FlightLogRow>& log, const std::string& run_json) {
  std::string out = std::string("# format: ") + kFlightLogFormat + "\n";
  if (!run_json.empty()) {
    if (run_json.find('\n') != std::string::npos) throw std::logic_error("formatFlightLog: the run JSON must be one line");
    out += "# run: " + run_json + "\n";
  }
  out +=
      "t,target_w_px,target_w_py,target_w_pz,target_w_qw,target_w_qx,target_w_qy,target_w_qz,"
      "target_w_vx,target_w_vy,target_w_vz,"
      "quad_w_px,quad_w_py,quad_w_pz,quad_w_qw,quad_w_qx,quad_w_qy,quad_w_qz,quad_w_vx,quad_w_vy,quad_w_vz,"
      "quad_b_wx,quad_b_wy,quad_b_wz,quad_thrust_mps2,"
      "rel_true_px,rel_true_py,rel_true_pz,rel_true_vx,rel_true_vy,rel_true_vz,"
      "rel_true_qw,rel_true_qx,rel_true_qy,rel_true_qz,"
      "rel_est_px,rel_est_py,rel_est_pz,rel_est_vx,rel_est_vy,rel_est_vz,"
      "rel_est_qw,rel_est_qx,rel_est_qy,rel_est_qz,"
      "imu_n_fx,imu_n_fy,imu_n_fz,imu_n_wx,imu_n_wy,imu_n_wz,imu_n_betax,imu_n_betay,imu_n_betaz,"
      "ref_px,ref_py,ref_pz,ref_vx,ref_vy,ref_vz,ref_qw,ref_qx,ref_qy,ref_qz,"
      "cmd_thrust_mps2,cmd_wx,cmd_wy,cmd_wz,solver_status,solver_fallback,solver_time_us,sqp_iterations,"
      "qp_iterations,solver_gap,e,e_true,"
      "est_stamp,faults,contact_force_n,wind_w_vx,wind_w_vy,wind_w_vz,cmd_delay_s,"
      "meas_px,meas_py,meas_pz,e_x0,input_time_us,step_time_us\n";
  auto put = [&out](double value) {
    out += formatNumber(value);
    out += ',';
  };
  auto put3 = [&](const Eigen::Vector3d& v) { put(v.x()), put(v.y()), put(v.z()); };
  auto put4 = [&](const Eigen::Quaterniond& q) { put(q.w()), put(q.x()), put(q.y()), put(q.z()); };
  for (const FlightLogRow& r : log) {
    put(r.t_s);
    put3(r.target.position_W_m), put4(r.target.q_WN), put3(r.target.velocity_W_mps);
    put3(r.quadrotor.position_W_m), put4(r.quadrotor.q_WB), put3(r.quadrotor.velocity_W_mps);
    put3(r.quadrotor.rate_B_radps), put(r.quadrotor.thrust_mps2);
    put3(r.truth.p_N_m), put3(r.truth.v_N_mps), put4(r.truth.q_NB);
    put3(r.estimate.p_N_m), put3(r.estimate.v_N_mps), put4(r.estimate.q_NB);
    put3(r.imu.specific_force_N_mps2), put3(r.imu.rate_N_radps), put3(r.imu.angular_accel_N_radps2);
    put3(r.reference.p_N_m), put3(r.reference.v_N_mps), put4(r.reference.q_NB);
    put(r.command.thrust_mps2), put3(r.command.rate_B_radps);
    out += mpc::solveStatusName(r.info.status);
    out += ',';
    put(r.info.fallback ? 1.0 : 0.0), put(r.info.time_us), put(r.info.sqp_iterations), put(r.info.qp_iterations);
    put(r.info.gap_norm);
    put(r.error_m);
    put(r.true_error_m);
    put(r.estimate_stamp_s), put(static_cast<double>(r.faults)), put(r.contact_force_N), put3(r.wind_W_mps);
    put(r.command_delay_s);
    put3(r.measured_p_N_m), put(r.x0_error_m), put(r.input_time_us);
    out += formatNumber(r.step_time_us);
    out += '\n';
  }
  return out;
}

void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json) {
  writeFileAtomically(path, formatFlightLog(log, run_json));
}

bool looksLikeFlightLog(const std::string& path) {
  std::ifstream in(path);
  const std::string wanted = std::string("# format: ") + kFlightLogFormat + "\n";
  const std::string wanted_v1 = std::string("# format: ") + kFlightLogFormatV1 + "\n";  // the same length
  std::string first(wanted.size(), '\0');  // a bounded look: the file may have no line end at all
  in.read(first.data(), static_cast<std::streamsize>(first.size()));
  return in.gcount() == static_cast<std::streamsize>(wanted.size()) && (first == wanted || first == wanted_v1);
}

// Streams the lines once (a pipe works) and refuses as it goes: the row limit, non-finite
// values, time that does not increase; a huge log is refused early, in bounded memory.
std::vector<LoggedPose> readFlightLogPoses(InputLines& in, const std::string& path) {
  std::string_view view;
  std::string line;
  int line_number = 0;
  auto where = [&] { return path + ":" + std::to_string(line_number) + ": "; };
  // '#' header lines first (the format line must be one of them), then the column row.
  bool have_format = false;
  while (true) {
    if (!in.next(view)) throw InputError(path + ": no column row: not a flight log");
    line = view;
    ++line_number;
    if (line.empty() || line[0] != '#') break;
    if (line.rfind("# format:", 0) == 0) {
      if (!isFlightLogFormatLine(line))
        throw InputError(where() + "format: expected '" + kFlightLogFormat + "', got '" + line.substr(9) + "'");
      have_format = true;
    }
  }
  if (!have_format)
    throw InputError(path + ":1: the first line must be '# format: " + std::string(kFlightLogFormat) + "': not a flight log");
  std::vector<std::string> names;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    names.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const char* wanted[] = {"t", "rel_true_px", "rel_true_py", "rel_true_pz", "rel_true_qw", "rel_true_qx", "rel_true_qy", "rel_true_qz"};
  std::size_t column[8];
  for (int i = 0; i < 8; ++i) {
    const auto it = std::find(names.begin(), names.end(), wanted[i]);
    if (it == names.end()) throw InputError(where() + "column '" + wanted[i] + "' is missing: not a flight log");
    column[i] = static_cast<std::size_t>(it - names.begin());
  }
  std::vector<LoggedPose> poses;
  std::vector<std::string> fields;
  std::vector<double> numbers;
  while (in.next(view)) {
    line = view;
    ++line_number;
    if (line.empty()) continue;
    if (in.cut()) throw InputError(where() + "the last line has no line end: the file was cut off mid-row");
    if (poses.size() >= kMaxFlightLogRows)
      throw InputError(where() + "more than " + std::to_string(kMaxFlightLogRows) + " rows (an hour at 100 Hz), the limit of a flight log");
    fields.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (fields.size() != names.size())
      throw InputError(where() + "expected " + std::to_string(names.size()) + " values, got " + std::to_string(fields.size()));
    // Every value is checked, not only those read: a NaN means the log is not sound, except
    // in what the controller was given (an estimate under a NaN fault) and the error on it.
    numbers.assign(fields.size(), 0.0);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (names[i] == "solver_status") continue;
      const std::string& text = fields[i];
      char* end = nullptr;
      numbers[i] = std::strtod(text.c_str(), &end);
      const bool may_be_nan = names[i].rfind("rel_est_", 0) == 0 || names[i].rfind("meas_", 0) == 0 || names[i] == "e" || names[i] == "e_x0";
      if (text.empty() || *end != '\0' || !(std::isfinite(numbers[i]) || (may_be_nan && std::isnan(numbers[i]))))
        throw InputError(where() + names[i] + ": expected a finite number, got '" + text + "'");
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = numbers[column[i]];
    if (!poses.empty() && !(v[0] > poses.back().t_s))
      throw InputError(where() + "t: " + formatNumber(v[0]) + " does not increase");
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-6)
      throw InputError(where() + "rel_true_q: norm " + formatNumber(q.norm()) + ", expected 1");
    poses.push_back({v[0], {v[1], v[2], v[3]}, q});
  }
  if (poses.empty()) throw InputError(path + ": no rows");
  return poses;
}

std::vector<LoggedPose> readFlightLogPoses(const std::string& path) {
  InputLines in(path, kMaxCsvBytes);  // a directory or a device is refused before it is read
  return readFlightLogPoses(in, path);
}

}  // namespace coni::sim
