#pragma once
// The closed loop: the world-frame simulator, the CoNi-MPC controller at its control rate
// on the newest estimate and filtered IMU, the reference window; the flight log and the
// paper's metrics.
#include <array>
#include <string>
#include <vector>

#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

struct FlightOptions {
  double duration_s = 20.0;
  double control_period_s = 0.01;    // 100 Hz, as in the paper
  bool stop_at_touchdown = false;    // for a reference that ends on the pad
  double touchdown_height_m = 0.02;  // true relative height that counts as touching the pad
  bool keep_log = true;
};

struct Touchdown {
  bool reached = false;
  double time_s = 0.0;
  double position_error_m = 0.0;    // horizontal distance from the pad centre then
  double relative_speed_mps = 0.0;  // |v| then
};

struct FlightMetrics {
  int steps = 0;
  double mean_error_m = 0.0;        // the paper's e: |p_est - p_ref(0)|, mean over the steps
  double max_error_m = 0.0;
  double mean_true_error_m = 0.0;   // |p_true - p_ref(0)|
  double max_true_error_m = 0.0;
  double solver_time_median_us = 0.0, solver_time_p99_us = 0.0, solver_time_max_us = 0.0;
  std::array<int, mpc::kSolveStatusCount> status_counts{};
  int fallbacks = 0;
  bool ends_on_pad = false;
  Touchdown touchdown;
};

// One row of the flight log (docs/flight-log.md).
struct FlightLogRow {
  double t_s;
  TargetState target;
  QuadrotorState quadrotor;
  mpc::RelativeState truth, estimate;
  mpc::FrameMotion imu;
  mpc::StageReference reference;
  mpc::Command command;
  mpc::SolveInfo info;
  double error_m, true_error_m;
};

struct FlightResult {
  FlightMetrics metrics;
  std::vector<FlightLogRow> log;
};

// Flies `window` with the quadrotor starting at the window's first point: its position,
// velocity and attitude.
// Throws InputError for invalid configs.
FlightResult fly(SimulatorConfig simulator_config, const mpc::ControllerConfig& controller_config,
                 const mpc::ReferenceWindow& window, const FlightOptions& options);

// The log as CSV (docs/flight-log.md): '# format: coni-flight-log 1', then, when given, the
// line '# run: RUN_JSON' (sim/run_report.hpp), then the column row and one row per step.
inline constexpr const char* kFlightLogFormat = "coni-flight-log 1";
std::string formatFlightLog(const std::vector<FlightLogRow>& log, const std::string& run_json = "");
// Atomically (temporary file, then rename).
void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json = "");

// The true relative poses of a flight log, for the clearance check. Throws InputError
// "path:line: column: what" for a missing column, a malformed or non-finite value, or time
// that does not increase.
struct LoggedPose {
  double t_s;
  Eigen::Vector3d p_N_m;
  Eigen::Quaterniond q_NB;
};
std::vector<LoggedPose> readFlightLogPoses(const std::string& path);
bool looksLikeFlightLog(const std::string& path);  // its first line is the flight-log format line

}  // namespace coni::sim
