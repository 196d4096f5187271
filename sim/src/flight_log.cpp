#include "coni/sim/flight_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "coni/common/csv.hpp"
#include "coni/common/error.hpp"
#include "coni/common/json_read.hpp"

namespace coni::sim {

namespace {

// The column row of the log with truth; a real flight's is the same without the truth group.
constexpr const char* kColumnRow =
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
    "meas_px,meas_py,meas_pz,e_x0,input_time_us,step_time_us,"
    "est_n_bias_x_mps2,est_n_bias_y_mps2,est_n_bias_z_mps2,est_n_world_bias_x_mps2,est_n_world_bias_y_mps2,est_n_world_bias_z_mps2";

std::vector<std::string> splitColumnRow(std::string_view row) {
  std::vector<std::string_view> fields;
  splitCsvFields(row, fields);
  return std::vector<std::string>(fields.begin(), fields.end());
}

}  // namespace

bool isFlightLogTruthColumn(std::string_view name) {
  // The simulator's truth: both world bodies and the quadrotor's actual rates and thrust (what
  // its rotors and rate loop really did, not a sensor's reading), the true relative state and
  // the error on it, and the world it flew in (faults injected, deck contact, wind).
  for (const std::string_view prefix : {"target_w_", "quad_w_", "quad_b_", "rel_true_", "wind_w_"})
    if (name.substr(0, prefix.size()) == prefix) return true;
  return name == "quad_thrust_mps2" || name == "e_true" || name == "faults" || name == "contact_force_n";
}

bool isFlightLogBiasColumn(std::string_view name) { return name.substr(0, 6) == "est_n_"; }

const std::vector<std::string>& flightLogBiasColumns() {
  static const std::vector<std::string> bias = [] {
    std::vector<std::string> out;
    for (const std::string& name : flightLogColumns())
      if (isFlightLogBiasColumn(name)) out.push_back(name);
    return out;
  }();
  return bias;
}

const std::vector<std::string>& flightLogTruthColumns() {
  static const std::vector<std::string> truth = [] {
    std::vector<std::string> out;
    for (const std::string& name : flightLogColumns())
      if (isFlightLogTruthColumn(name)) out.push_back(name);
    return out;
  }();
  return truth;
}

const std::vector<std::string>& flightLogColumns(FlightLogContent content) {
  static const std::vector<std::string> with_truth = splitColumnRow(kColumnRow);
  static const std::vector<std::string> onboard = [] {
    std::vector<std::string> out;
    for (const std::string& name : with_truth)
      if (!isFlightLogTruthColumn(name)) out.push_back(name);
    return out;
  }();
  return content == FlightLogContent::kWithTruth ? with_truth : onboard;
}

void logEstimatorBias(const onboard::OnboardStepInfo& step, const onboard::OnboardConfig& config, FlightLogRow& row) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  row.bias_N_mps2.setConstant(nan);
  row.world_bias_N_mps2.setConstant(nan);
  if (!step.from_estimator) return;
  row.bias_N_mps2 = step.specific_force_bias_N_mps2;
  if (config.estimator.filter.estimate_world_bias) row.world_bias_N_mps2 = step.world_bias_N_mps2;
}

std::string formatFlightLog(const std::vector<FlightLogRow>& log, const std::string& run_json, FlightLogContent content) {
  std::string out = std::string("# format: ") + kFlightLogFormat + "\n";
  if (!run_json.empty()) {
    if (run_json.find('\n') != std::string::npos) throw std::logic_error("formatFlightLog: the run JSON must be one line");
    out += "# run: " + run_json + "\n";
  }
  const bool truth = content == FlightLogContent::kWithTruth;
  if (truth) {
    out += kColumnRow;
  } else {
    const std::vector<std::string>& columns = flightLogColumns(content);
    for (std::size_t i = 0; i < columns.size(); ++i) out.append(i ? "," : "").append(columns[i]);
  }
  out += '\n';
  auto put = [&out](double value) {
    out += formatNumber(value);
    out += ',';
  };
  auto put3 = [&](const Eigen::Vector3d& v) { put(v.x()), put(v.y()), put(v.z()); };
  auto put4 = [&](const Eigen::Quaterniond& q) { put(q.w()), put(q.x()), put(q.y()), put(q.z()); };
  // The values in kColumnRow's order; the truth group's only into a log with truth.
  for (const FlightLogRow& r : log) {
    put(r.t_s);
    if (truth) {
      put3(r.target.position_W_m), put4(r.target.q_WN), put3(r.target.velocity_W_mps);
      put3(r.quadrotor.position_W_m), put4(r.quadrotor.q_WB), put3(r.quadrotor.velocity_W_mps);
      put3(r.quadrotor.rate_B_radps), put(r.quadrotor.thrust_mps2);
      put3(r.truth.p_N_m), put3(r.truth.v_N_mps), put4(r.truth.q_NB);
    }
    put3(r.estimate.p_N_m), put3(r.estimate.v_N_mps), put4(r.estimate.q_NB);
    put3(r.imu.specific_force_N_mps2), put3(r.imu.rate_N_radps), put3(r.imu.angular_accel_N_radps2);
    put3(r.reference.p_N_m), put3(r.reference.v_N_mps), put4(r.reference.q_NB);
    put(r.command.thrust_mps2), put3(r.command.rate_B_radps);
    out += mpc::solveStatusName(r.info.status);
    out += ',';
    put(r.info.fallback ? 1.0 : 0.0), put(r.info.time_us), put(r.info.sqp_iterations), put(r.info.qp_iterations);
    put(r.info.gap_norm);
    put(r.error_m);
    if (truth) put(r.true_error_m);
    put(r.estimate_stamp_s);
    if (truth) put(static_cast<double>(r.faults)), put(r.contact_force_N), put3(r.wind_W_mps);
    put(r.command_delay_s);
    put3(r.measured_p_N_m), put(r.x0_error_m), put(r.input_time_us), put(r.step_time_us);
    put3(r.bias_N_mps2), put(r.world_bias_N_mps2.x()), put(r.world_bias_N_mps2.y());
    out += formatNumber(r.world_bias_N_mps2.z());
    out += '\n';
  }
  return out;
}

void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json,
                    FlightLogContent content) {
  writeFileAtomically(path, formatFlightLog(log, run_json, content));
}

bool looksLikeFlightLog(const std::string& path) {
  std::ifstream in(path);
  const std::string wanted = std::string("# format: ") + kFlightLogFormat + "\n";
  const std::string wanted_v1 = std::string("# format: ") + kFlightLogFormatV1 + "\n";  // the same length
  std::string first(wanted.size(), '\0');  // a bounded look: the file may have no line end at all
  in.read(first.data(), static_cast<std::streamsize>(first.size()));
  return in.gcount() == static_cast<std::streamsize>(wanted.size()) && (first == wanted || first == wanted_v1);
}

namespace {

// Quaternion columns (w first) whose norm must be 1.
constexpr const char* kQuaternions[] = {"target_w_q", "quad_w_q", "rel_true_q", "rel_est_q", "ref_q"};
constexpr double kUnitTolerance = 1e-6;

// What the controller was given (an estimate under a NaN fault) and the errors on it.
bool anEstimate(const std::string& name) {
  return name.rfind("rel_est_", 0) == 0 || name.rfind("meas_", 0) == 0 || name == "e" || name == "e_x0";
}

// The start of the estimate_nan fault a simulated flight's run line turns on (its config in
// inputs.simulator), +inf when the line records none: no line, not one JSON object (its reader
// refuses that itself), an older coni's without the config, or the fault off.
double estimateNanStart(const std::string& run_json) {
  const double none = std::numeric_limits<double>::infinity();
  if (run_json.empty() || !jsonObjectError(run_json).empty()) return none;
  const std::string prefix = "inputs.simulator.faults.estimate_nan.";
  std::optional<double> start, duration;
  for (const JsonLeaf& leaf : flattenJson(run_json, '.')) {
    if (leaf.key.rfind(prefix, 0) != 0 || leaf.is_null) continue;
    double value = 0.0;
    const auto result = std::from_chars(leaf.text.data(), leaf.text.data() + leaf.text.size(), value);
    if (result.ec != std::errc() || result.ptr != leaf.text.data() + leaf.text.size()) continue;
    if (leaf.key == prefix + "start_s") start = value;
    if (leaf.key == prefix + "duration_s") duration = value;
  }
  return start && duration && *duration > 0.0 && std::isfinite(*start) ? *start : none;
}

}  // namespace

bool FlightLogReader::nextLine() {
  if (!in_.next(line_)) return false;
  cut_ = in_.cut();
  if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
  ++line_number_;
  return true;
}

std::string FlightLogReader::where() const { return source_ + ":" + std::to_string(line_number_) + ": "; }

std::size_t FlightLogReader::column(std::string_view name) const {
  return static_cast<std::size_t>(std::find(columns_.begin(), columns_.end(), name) - columns_.begin());
}

FlightLogReader::FlightLogReader(InputLines& in, std::string source, const FlightLogRules& rules)
    : in_(in), source_(std::move(source)), rules_(rules) {
  const std::string format_line = std::string("# format: ") + kFlightLogFormat;
  const std::string format_v1 = std::string("# format: ") + kFlightLogFormatV1;
  if (!nextLine() || !(line_ == format_line || (rules_.version_1 && line_ == format_v1)))
    throw InputError(source_ + ":1: expected '" + format_line + "': not a flight log" +
                     (line_.rfind("# format:", 0) == 0 ? " of this version" : ""));
  while (true) {
    if (!nextLine()) throw InputError(where() + "no column row");
    if (line_.empty() || line_[0] != '#') break;
    if (line_.rfind("# run:", 0) == 0) {
      if (run_line_ > 0) throw InputError(where() + "run: a second '# run:' line");
      std::string_view json = line_.substr(6);
      while (!json.empty() && json.front() == ' ') json.remove_prefix(1);
      run_json_ = std::string(json);
      run_line_ = line_number_;
    }
  }

  splitCsvFields(line_, fields_);
  columns_.assign(fields_.begin(), fields_.end());  // copied: the line lives until the next one only
  const std::vector<std::string>& all = flightLogColumns();
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const std::string& name = columns_[i];
    if (rules_.every_column && std::find(all.begin(), all.end(), name) == all.end())
      throw InputError(where() + "column " + std::to_string(i + 1) + " '" + name + "' is not a flight-log column");
    if (std::find(columns_.begin(), columns_.begin() + static_cast<long>(i), name) != columns_.begin() + static_cast<long>(i))
      throw InputError(where() + "column '" + name + "' appears twice");
  }
  // The truth group is there whole (a simulated flight) or not at all (a real flight's log).
  const std::vector<std::string>& truth = flightLogTruthColumns();
  const auto absent = [&](const std::string& name) { return column(name) == columns_.size(); };
  has_truth_ = !std::all_of(truth.begin(), truth.end(), absent);
  if (has_truth_) {
    if (const auto missing = std::find_if(truth.begin(), truth.end(), absent); missing != truth.end())
      throw InputError(where() + "column '" + *missing + "' is missing: a log has the truth group (" + truth.front() + " ... " +
                       truth.back() + ") whole or not at all");
  } else if (rules_.truth_required) {
    throw InputError(source_ + ": no truth columns (a real flight's log): " + rules_.truth_needed_for);
  }
  // The bias columns came within version 2: a log from before them has none, and is read.
  const std::vector<std::string>& bias = flightLogBiasColumns();
  if (!std::all_of(bias.begin(), bias.end(), absent))
    if (const auto missing = std::find_if(bias.begin(), bias.end(), absent); missing != bias.end())
      throw InputError(where() + "column '" + *missing + "' is missing: a log has the estimator's bias columns (" + bias.front() +
                       " ... " + bias.back() + ") all or none");
  const std::vector<std::string>& written = flightLogColumns(has_truth_ ? FlightLogContent::kWithTruth : FlightLogContent::kOnboard);
  for (const std::string& name : rules_.every_column ? written : rules_.required)
    if (absent(name) && (has_truth_ || !isFlightLogTruthColumn(name)) && !isFlightLogBiasColumn(name))
      throw InputError(where() + "column '" + name + "' is missing");
  t_column_ = column("t");
  status_column_ = column("solver_status");
  // The bias is NaN wherever the MPC flew without the estimator, whatever the rules.
  const bool need_fault = rules_.estimates_may_be_nan && rules_.estimates_nan_need_fault;
  estimate_nan_from_s_ = need_fault && has_truth_ ? estimateNanStart(run_json_) : -std::numeric_limits<double>::infinity();
  if (need_fault && !has_truth_) estimate_nan_from_s_ = std::numeric_limits<double>::infinity();  // a real flight has no fault
  for (const std::string& name : columns_) {
    const bool error = name == "e" || name == "e_x0";
    may_be_nan_.push_back((rules_.estimates_may_be_nan && anEstimate(name)) || isFlightLogBiasColumn(name) ||
                          (rules_.errors_may_be_nan && error));
    nan_needs_fault_.push_back(need_fault && anEstimate(name) && !(rules_.errors_may_be_nan && error));
  }
  for (const char* prefix : kQuaternions) {
    std::array<std::size_t, 4> q{};
    for (int k = 0; k < 4; ++k) q[k] = column(std::string(prefix) + "wxyz"[k]);
    if (std::all_of(q.begin(), q.end(), [&](std::size_t c) { return c < columns_.size(); })) {
      quaternions_.push_back(q);
      quaternion_names_.push_back(std::string(prefix) + "w..z");
    }
  }
}

bool FlightLogReader::next(std::vector<double>& row) {
  do {
    if (!nextLine()) return false;
  } while (line_.empty());
  if (cut_) throw InputError(where() + "the last line has no line end: the file was cut off mid-row");
  if (rows_ >= kMaxFlightLogRows)
    throw InputError(where() + "more than " + std::to_string(kMaxFlightLogRows) + " rows (an hour at 100 Hz), the limit of a flight log");
  splitCsvFields(line_, fields_);
  const std::size_t width = columns_.size();
  if (fields_.size() != width)
    throw InputError(where() + "expected " + std::to_string(width) + " values, got " + std::to_string(fields_.size()));
  row.resize(width);
  for (std::size_t i = 0; i < width; ++i) {
    const std::string_view field = fields_[i];
    if (i == status_column_) {
      int code = -1;
      for (int s = 0; s < mpc::kSolveStatusCount; ++s)
        if (field == mpc::solveStatusName(static_cast<mpc::SolveStatus>(s))) code = s;
      if (code < 0) throw InputError(where() + columns_[i] + ": unknown solver status '" + std::string(field) + "'");
      row[i] = code;
      continue;
    }
    double value = 0.0;
    const auto result = std::from_chars(field.data(), field.data() + field.size(), value);
    if (field.empty() || result.ec != std::errc() || result.ptr != field.data() + field.size() ||
        !(std::isfinite(value) || (may_be_nan_[i] && std::isnan(value))))
      throw InputError(where() + columns_[i] + ": expected a finite number, got '" + std::string(field) + "'");
    row[i] = value;
  }
  if (rows_ > 0 && !(row[t_column_] > last_t_s_))
    throw InputError(where() + "t: " + formatNumber(row[t_column_]) + " does not increase (the row before: " +
                     formatNumber(last_t_s_) + ")");
  if (!(row[t_column_] >= estimate_nan_from_s_))
    for (std::size_t i = 0; i < width; ++i)
      if (nan_needs_fault_[i] && std::isnan(row[i]))
        throw InputError(where() + columns_[i] + ": expected a finite number, got 'nan' " +
                         (std::isfinite(estimate_nan_from_s_)
                              ? "before the estimate_nan fault's start at " + formatNumber(estimate_nan_from_s_) +
                                    " s (the run line's inputs.simulator.faults.estimate_nan.start_s)"
                              : has_truth_ ? std::string("(no estimate_nan fault in the log's run line explains a NaN estimate)")
                                           : std::string("(a real flight's log: no simulated fault explains a NaN estimate)")));
  for (std::size_t k = 0; k < quaternions_.size(); ++k) {
    const auto& q = quaternions_[k];
    const double norm = std::sqrt(row[q[0]] * row[q[0]] + row[q[1]] * row[q[1]] + row[q[2]] * row[q[2]] + row[q[3]] * row[q[3]]);
    if (std::isnan(norm) && may_be_nan_[q[0]]) continue;  // an estimate under a NaN fault
    if (!(std::abs(norm - 1.0) <= kUnitTolerance))
      throw InputError(where() + quaternion_names_[k] + ": norm " + formatNumber(norm) + ", expected 1");
  }
  last_t_s_ = row[t_column_];
  ++rows_;
  return true;
}

std::vector<LoggedPose> readFlightLogPoses(InputLines& in, const std::string& path) {
  static const std::vector<std::string> truth = {"t",           "rel_true_px", "rel_true_py", "rel_true_pz",
                                                 "rel_true_qw", "rel_true_qx", "rel_true_qy", "rel_true_qz"};
  FlightLogRules rules{false, truth, true, true};
  rules.truth_needed_for = "the clearance check needs the true relative poses rel_true_p*, rel_true_q*";
  FlightLogReader reader(in, path, rules);
  std::size_t column[8];
  for (int i = 0; i < 8; ++i) column[i] = reader.column(truth[static_cast<std::size_t>(i)]);
  std::vector<LoggedPose> poses;
  std::vector<double> v;
  while (reader.next(v))
    poses.push_back({v[column[0]], {v[column[1]], v[column[2]], v[column[3]]},
                     Eigen::Quaterniond(v[column[4]], v[column[5]], v[column[6]], v[column[7]])});
  if (poses.empty()) throw InputError(path + ": no rows");
  return poses;
}

std::vector<LoggedPose> readFlightLogPoses(const std::string& path) {
  InputLines in(path, kMaxCsvBytes);  // a directory or a device is refused before it is read
  return readFlightLogPoses(in, path);
}

namespace {

// A string (or null) input of the run, `"inputs":{..."key":"text"...}`: nullopt when the key is
// absent (or the log has no run line); "" for null. The run line was checked when read.
std::optional<std::string> runInput(const std::string& run_json, const std::string& key) {
  if (run_json.empty()) return std::nullopt;
  for (const JsonLeaf& leaf : flattenJson(run_json, '.'))
    if (leaf.key == "inputs." + key) return leaf.text;
  return std::nullopt;
}

}  // namespace

void requireFlownFile(const std::string& run_json, const std::string& log_source, const std::string& what,
                      const std::string& option, const std::string& path, const std::string& digest) {
  const std::optional<std::string> flown = runInput(run_json, what + "_fnv1a64");
  if (!flown || *flown == digest) return;
  const std::string flown_path = runInput(run_json, what).value_or("");
  if (flown->empty())
    throw InputError(option + " " + path + ": " + log_source + " was flown without a " + what + " (its run line: " + what +
                     " null), so this is not the one it flew");
  throw InputError(option + " " + path + ": not the " + what + " " + log_source + " flew: its bytes' fnv1a64 is " + digest +
                   ", the log's run line records " + (flown_path.empty() ? std::string("one") : "'" + flown_path + "'") +
                   " with fnv1a64 " + *flown);
}

}  // namespace coni::sim
