#pragma once
// The flight log (docs/flight-log.md): its rows, the one writer and the one reader of its CSV.
#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "coni/common/files.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

// One row of the flight log (docs/flight-log.md).
struct FlightLogRow {
  double t_s = 0.0;
  TargetState target;
  QuadrotorState quadrotor;
  mpc::RelativeState truth, estimate;  // estimate: the MPC's x0 (at estimate_stamp_s)
  Eigen::Vector3d measured_p_N_m = Eigen::Vector3d::Zero();  // the newest measurement's position (e is taken on it)
  mpc::FrameMotion imu;                // the frame motion the MPC held
  mpc::StageReference reference;       // at t_s
  mpc::Command command;
  mpc::SolveInfo info;
  double error_m = 0.0, true_error_m = 0.0, x0_error_m = 0.0;  // e, e_true, e_x0 (FlightMetrics)
  double input_time_us = 0.0, step_time_us = 0.0;             // OnboardCost
  // Appended columns (docs/flight-log.md).
  double estimate_stamp_s = 0.0;  // the time the estimate describes: the measurement's stamp, or on the estimator the command's apply time
  unsigned faults = 0;
  double contact_force_N = 0.0;
  Eigen::Vector3d wind_W_mps = Eigen::Vector3d::Zero();
  double command_delay_s = 0.0;
  // The estimator's specific-force bias removed from f (b + b_W) and its part fixed in W (b_W),
  // both in N: NaN on a step the MPC did not run on the estimator (the baseline preset, before
  // its first measurement), the world part NaN too without its state (estimate_world_bias off).
  Eigen::Vector3d bias_N_mps2 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d world_bias_N_mps2 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

// The estimator's biases of one controller step into `row`: the MPC's on the estimator, else
// NaN; the world part NaN too when `config` has no world-bias state. The simulator's loop and
// the onboard runtime log them alike.
void logEstimatorBias(const onboard::OnboardStepInfo& step, const onboard::OnboardConfig& config, FlightLogRow& row);

// The log as CSV (docs/flight-log.md): '# format: ' kFlightLogFormat, then, when given, the
// line '# run: RUN_JSON' (sim/run_report.hpp), then the column row and one row per step.
// Version 2: e is the newest measurement's error (version 1's e was e_x0's for the estimator),
// e_x0, input_time_us and step_time_us appended, quad_thrust_mps2 the true force over the true
// mass. Readers take both.
inline constexpr const char* kFlightLogFormat = "coni-flight-log 2";
inline constexpr const char* kFlightLogFormatV1 = "coni-flight-log 1";

// What a log carries. The simulator knows the truth (both bodies in W, the true relative state,
// e_true, the faults it injected, contact, wind: the truth group, docs/flight-log.md); a real
// flight's log knows what the onboard computer knew and leaves the truth group out, every other
// column in the same order. Its column row tells a reader which kind a log is.
// kOnboard leaves the rows' truth fields unread (target, quadrotor, truth, true_error_m,
// faults, contact_force_N, wind_W_mps).
enum class FlightLogContent { kWithTruth, kOnboard };

std::string formatFlightLog(const std::vector<FlightLogRow>& log, const std::string& run_json = "",
                            FlightLogContent content = FlightLogContent::kWithTruth);
// Atomically (temporary file, then rename).
void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json = "",
                    FlightLogContent content = FlightLogContent::kWithTruth);

// The true relative poses of a flight log, for the clearance check. Throws InputError
// "path:line: column: what" for a missing column, a malformed or non-finite value, or time
// that does not increase; "path: no truth columns (a real flight's log): ..." for a log
// without the truth group (the check is of the true poses, not the estimate's).
struct LoggedPose {
  double t_s;
  Eigen::Vector3d p_N_m;
  Eigen::Quaterniond q_NB;
};
// The longest log coni writes: 3600 s at 100 Hz. A reader refuses more rows as it reads them.
inline constexpr std::size_t kMaxFlightLogRows = 360000;
// Refused, too, past kMaxFlightLogRows rows or kMaxCsvBytes (common/files.hpp), while reading.
std::vector<LoggedPose> readFlightLogPoses(const std::string& path);
// The same from lines being read (`source` names them in errors): an input read once.
std::vector<LoggedPose> readFlightLogPoses(InputLines& in, const std::string& source);
bool looksLikeFlightLog(const std::string& path);  // its first line is the flight-log format line

// The columns formatFlightLog writes for `content`, in its order.
const std::vector<std::string>& flightLogColumns(FlightLogContent content = FlightLogContent::kWithTruth);
// The truth group, in the writer's order: the columns a real flight's log leaves out.
const std::vector<std::string>& flightLogTruthColumns();
bool isFlightLogTruthColumn(std::string_view name);
// The estimator's bias columns (est_n_bias_*, est_n_world_bias_*), the last of the row: NaN where
// the MPC flew without the estimator. Appended within version 2, so a reader finds them by name
// and takes a log without them (an older coni's) as it is; a part of them is refused.
const std::vector<std::string>& flightLogBiasColumns();
bool isFlightLogBiasColumn(std::string_view name);

// Throws InputError unless the file given as `option` (`path`, its bytes' FNV-1a 64 `digest`)
// is the `what` ("reference" or "scene") that the log read from `log_source` flew, by its run
// line's inputs (`reference_fnv1a64`, `scene_fnv1a64`; `run_json` checked as one JSON object):
// another file, or one given for a log that flew none, is refused naming both. A log without
// that record (no run line, an older coni) passes.
void requireFlownFile(const std::string& run_json, const std::string& log_source, const std::string& what,
                      const std::string& option, const std::string& path, const std::string& digest);

// What a reader asks of a log. The clearance check reads the truth poses of either version
// (and of a log whose estimate went NaN under a fault, whatever its estimates); the playback
// page and the export every column of this version, an estimate NaN only where its fault
// explains it (below). A log has the truth group whole or not at all: a part of it is refused
// whatever the rules, naming the first column missing.
//
// A NaN estimate explained by its fault: the simulator's estimate_nan fault makes the
// measurements that arrive NaN, so the rel_est_*, meas_*, e and e_x0 of a simulated flight
// are NaN from the fault's window on, for as long as NaN measurements arrive (a latency after
// the window ends). With `estimates_nan_need_fault` such a NaN is taken only from a log that
// records that fault: one with the truth group whose run line turns it on
// (`inputs.simulator.faults.estimate_nan.duration_s` > 0), and only on rows at or after its
// `start_s` (no window opens before it). Anything else -- a real flight's log (no simulator, no
// fault), a simulated one without its run line, a NaN before the fault -- is refused, naming
// the row and the column and saying so.
struct FlightLogRules {
  bool every_column = false;            // the writer's columns (of the log's kind), each once, nothing else; else `required` among others
  std::vector<std::string> required;    // a truth column here is required only of a log with truth
  bool version_1 = true;                // kFlightLogFormatV1 is read too
  bool estimates_may_be_nan = true;     // rel_est_*, meas_*, e and e_x0 may be NaN
  bool errors_may_be_nan = false;       // e and e_x0 may be NaN (coni onboard's rows without a step: the minimum thrust after touchdown)
  bool truth_required = true;           // a log without the truth group (a real flight's) is refused
  std::string truth_needed_for = "this reader needs the simulator's truth";  // the refusal's reason
  bool estimates_nan_need_fault = false;  // with estimates_may_be_nan: only under the estimate_nan fault the log records (above)
};

// The one flight-log reader: it streams the lines once (a pipe works) and refuses as it goes,
// so that a huge log is refused at the row limit in bounded memory. Each error is an
// InputError "source:line: what" naming the column.
class FlightLogReader {
 public:
  // Reads the format line (the first), the '#' lines (one '# run:' at most) and the column row.
  FlightLogReader(InputLines& in, std::string source, const FlightLogRules& rules);
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t column(std::string_view name) const;  // its index; columns().size() when absent
  bool hasTruth() const { return has_truth_; }  // false: a real flight's log (the truth group absent)
  const std::string& runJson() const { return run_json_; }  // the '# run:' line's text, unchecked; empty when absent
  int runLine() const { return run_line_; }
  // The next row's values in column order (solver_status as its mpc::SolveStatus code); false
  // at the end. Refuses a row cut off, of another width, past kMaxFlightLogRows, a value that
  // is not a number (finite, or NaN where the rules allow), a quaternion off unit norm, or time
  // that does not increase.
  bool next(std::vector<double>& values);
  std::string where() const;  // "source:line: " of the line read last
  std::size_t rows() const { return rows_; }

 private:
  bool nextLine();
  InputLines& in_;
  std::string source_;
  FlightLogRules rules_;
  std::string_view line_;
  bool cut_ = false;
  int line_number_ = 0;
  std::vector<std::string> columns_;
  std::string run_json_;
  int run_line_ = 0;
  bool has_truth_ = true;
  std::size_t rows_ = 0, t_column_ = 0, status_column_ = 0;
  std::vector<bool> may_be_nan_;
  std::vector<bool> nan_needs_fault_;  // NaN only from estimate_nan_from_s_ on
  double estimate_nan_from_s_ = 0.0;   // the estimate_nan fault's start_s; +inf when the log records none
  std::vector<std::array<std::size_t, 4>> quaternions_;  // the w, x, y, z columns present
  std::vector<std::string> quaternion_names_;
  std::vector<std::string_view> fields_;
  double last_t_s_ = 0.0;
};

}  // namespace coni::sim
