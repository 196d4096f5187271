#include "coni/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/rotation.hpp"

namespace coni::sim {

FlightResult fly(SimulatorConfig simulator_config, const mpc::ControllerConfig& controller_config,
                 const mpc::ReferenceWindow& window, const FlightOptions& options) {
  requireField(options.duration_s > 0.0, "duration_s", "> 0", options.duration_s);
  requireField(options.control_period_s >= simulator_config.step_s, "control_period_s", ">= the simulation step",
               options.control_period_s);
  // The quadrotor starts on the reference's first state: a lap is flown from speed, not from rest.
  const mpc::StageReference start = window.at(0.0, false);
  simulator_config.initial_position_N_m = start.p_N_m;
  simulator_config.initial_velocity_N_mps = start.v_N_mps;
  simulator_config.initial_rotation_N_rad = rotationVectorFromQuaternion(start.q_NB);
  Simulator simulator(simulator_config);
  mpc::Controller controller(controller_config);
  const int N = controller.horizon();
  std::vector<mpc::StageReference> references(N + 1);

  FlightResult result;
  FlightMetrics& m = result.metrics;
  std::vector<double> times_us;
  const long steps = std::lround(options.duration_s / options.control_period_s);
  times_us.reserve(steps);
  if (options.keep_log) result.log.reserve(steps);
  m.ends_on_pad = options.stop_at_touchdown;
  for (long i = 0; i < steps; ++i) {
    const double t = simulator.time_s();
    const mpc::RelativeState truth = simulator.trueRelativeState();
    const mpc::RelativeState estimate = simulator.estimatedRelativeState();
    const mpc::FrameMotion imu = simulator.imu().filtered();
    window.fill(t, controller_config.step_s, controller_config.feedforward, references);
    mpc::SolveInfo info;
    const mpc::Command command = controller.step(t, estimate, imu, references, info);

    const double error = (estimate.p_N_m - references[0].p_N_m).norm();
    const double true_error = (truth.p_N_m - references[0].p_N_m).norm();
    ++m.steps;
    m.mean_error_m += error;
    m.max_error_m = std::max(m.max_error_m, error);
    m.mean_true_error_m += true_error;
    m.max_true_error_m = std::max(m.max_true_error_m, true_error);
    times_us.push_back(info.time_us);
    ++m.status_counts[static_cast<int>(info.status)];
    m.fallbacks += info.fallback;
    if (options.keep_log)
      result.log.push_back({t, simulator.target(), simulator.quadrotor(), truth, estimate, imu, references[0], command, info,
                            error, true_error});
    if (options.stop_at_touchdown && truth.p_N_m.z() <= options.touchdown_height_m) {
      m.touchdown = {true, t, truth.p_N_m.head<2>().norm(), truth.v_N_mps.norm()};
      break;
    }
    simulator.advance(command, options.control_period_s);
  }
  if (options.stop_at_touchdown && !m.touchdown.reached) {
    const mpc::RelativeState truth = simulator.trueRelativeState();
    m.touchdown = {false, simulator.time_s(), truth.p_N_m.head<2>().norm(), truth.v_N_mps.norm()};
  }
  if (m.steps > 0) {
    m.mean_error_m /= m.steps;
    m.mean_true_error_m /= m.steps;
    std::sort(times_us.begin(), times_us.end());
    m.solver_time_median_us = times_us[times_us.size() / 2];
    m.solver_time_p99_us = times_us[std::min(times_us.size() - 1, static_cast<std::size_t>(0.99 * times_us.size()))];
    m.solver_time_max_us = times_us.back();
  }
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
      "qp_iterations,solver_gap,e,e_true\n";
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
    out += formatNumber(r.true_error_m);
    out += '\n';
  }
  return out;
}

void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json) {
  writeFileAtomically(path, formatFlightLog(log, run_json));
}

bool looksLikeFlightLog(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  return std::getline(in, first) && first == std::string("# format: ") + kFlightLogFormat;
}

std::vector<LoggedPose> readFlightLogPoses(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::string line;
  int line_number = 0;
  // '#' header lines first (the format line must be one of them), then the column row.
  bool have_format = false;
  while (true) {
    if (!std::getline(in, line)) throw InputError(path + ": no column row: not a flight log");
    ++line_number;
    if (line.empty() || line[0] != '#') break;
    if (line.rfind("# format:", 0) == 0) {
      if (line != std::string("# format: ") + kFlightLogFormat)
        throw InputError(path + ":" + std::to_string(line_number) + ": format: expected '" + kFlightLogFormat + "', got '" +
                         line.substr(9) + "'");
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
    if (it == names.end())
      throw InputError(path + ":" + std::to_string(line_number) + ": column '" + wanted[i] + "' is missing: not a flight log");
    column[i] = static_cast<std::size_t>(it - names.begin());
  }
  std::vector<LoggedPose> poses;
  std::vector<std::string> fields;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    if (in.eof()) throw InputError(path + ":" + std::to_string(line_number) + ": the last line has no line end: the file was cut off mid-row");
    fields.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (fields.size() != names.size())
      throw InputError(path + ":" + std::to_string(line_number) + ": expected " + std::to_string(names.size()) + " values, got " +
                       std::to_string(fields.size()));
    // Every value is checked, not only those read: a NaN anywhere means the log is not sound.
    std::vector<double> numbers(fields.size(), 0.0);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (names[i] == "solver_status") continue;
      const std::string& text = fields[i];
      char* end = nullptr;
      numbers[i] = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(numbers[i]))
        throw InputError(path + ":" + std::to_string(line_number) + ": " + names[i] + ": expected a finite number, got '" + text + "'");
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = numbers[column[i]];
    if (!poses.empty() && !(v[0] > poses.back().t_s))
      throw InputError(path + ":" + std::to_string(line_number) + ": t: " + formatNumber(v[0]) + " does not increase");
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-6)
      throw InputError(path + ":" + std::to_string(line_number) + ": rel_true_q: norm " + formatNumber(q.norm()) + ", expected 1");
    poses.push_back({v[0], {v[1], v[2], v[3]}, q});
  }
  if (poses.empty()) throw InputError(path + ": no rows");
  return poses;
}

}  // namespace coni::sim
