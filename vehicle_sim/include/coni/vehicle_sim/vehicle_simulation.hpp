#pragma once
// coni's simulator as the three systems a MAVLink link meets (docs/vehicle-sim.md): the
// autopilot (system 1: PX4's subset, autopilot.hpp), the target vehicle (system 2: its IMU) and
// the relative localisation (system 3: ODOMETRY), without IO: the caller hands in received
// frames and the time, and sends what comes out. Time is the simulation's, 0 at the start; the
// runner (runner.hpp) keeps it on CLOCK_MONOTONIC.
//
// The quadrotor flies the simulator's world (sim::Simulator): before the autopilot obeys
// setpoints it is held at the start relative to the target (a pilot holding it in position
// mode); armed in OFFBOARD the newest setpoint's command goes to the rate loop at once (the
// link's delay is the real one: the profile's simulated command delay is not used); in the
// failsafe and in any other armed mode after it flew, a hold on the truth (holdCommand); once
// on the deck without a contact model, and disarmed on the deck, it stays where it touched down.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/messages.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/vehicle_sim/autopilot.hpp"

namespace coni::vehicle_sim {

inline constexpr std::uint8_t kTargetSystem = 2;
inline constexpr std::uint8_t kLocalisationSystem = 3;


struct StreamRates {
  double autopilot_imu_hz = 50.0;       // HIGHRES_IMU of the quadrotor
  double attitude_hz = 50.0;            // ATTITUDE_QUATERNION
  double local_odometry_hz = 30.0;      // the autopilot's ODOMETRY in local NED (0: off)
  double timesync_hz = 10.0;            // the autopilot's own TIMESYNC requests (0: off)
  void visit(ConfigVisitor& v);  // the fields with their ranges
};

struct VehicleSimOptions {
  Eigen::Vector3d start_N_m{-1.0, 0.0, 2.0};  // held here (relative to the target) until setpoints are obeyed
  StreamRates rates;
  // Test hooks: the stream stops at this simulation time (NaN: never).
  double stop_odometry_at_s = std::numeric_limits<double>::quiet_NaN();
  double stop_target_imu_at_s = std::numeric_limits<double>::quiet_NaN();
  // Clocks: the target's boot time and the UNIX time at simulation time 0.
  double target_boot_age_s = 1000.0;
  double unix_at_start_s = 1.7e9;
  // The paper's estimate (localisation.rate_hz 0) is drawn at this period: ODOMETRY at 100 Hz.
  double measurement_period_s = 0.01;
  // e_true against the reference (null: not measured) from the arrival of "coni: tracking",
  // over the flight's length (sim::FlightRules: 20 s for a point); a landing ends at touchdown.
  const mpc::ReferenceWindow* reference = nullptr;
  double flight_duration_s = 20.0;
  bool landing = false;
  double pad_radius_m = 0.25;             // sim::FlightOptions's
  double touchdown_max_speed_mps = 1.0;   // sim::FlightOptions's
  // PX4 forwards other components' messages: the mission computer's HEARTBEAT comes back to
  // it under its own ids (system 1, component 191), which it must take for an echo.
  bool forward_heartbeats = true;
  double truth_period_s = 0.01;           // a truth-log row this often
  bool keep_truth = true;
  // The fields with their ranges (the reference is not a field); validateConfig checks them
  // and validate() the test hooks, whose NaN (never) no range holds.
  void visit(ConfigVisitor& v);
  void validate() const;
};

// A message and who sends it.
using OutgoingMessage = std::variant<mavlink::Heartbeat, mavlink::CommandAck, mavlink::Statustext, mavlink::HighresImu,
                                     mavlink::AttitudeQuaternion, mavlink::Odometry, mavlink::Timesync>;
struct Outgoing {
  std::uint8_t system_id = 0, component_id = 0;
  OutgoingMessage message;
};

// One row of the truth log (docs/vehicle-sim.md).
struct TruthRow {
  double t_s = 0.0;  // simulation time
  sim::TargetState target;
  sim::QuadrotorState quadrotor;
  mpc::RelativeState truth;
  mpc::Command command;               // applied to the rate loop in this period
  std::uint32_t custom_mode = 0;
  bool armed = false, obeying = false, failsafe = false, held = false;
  double track_t_s = std::numeric_limits<double>::quiet_NaN();  // since "coni: tracking"; NaN before
  Eigen::Vector3d reference_N_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double true_error_m = std::numeric_limits<double>::quiet_NaN();
};

struct TouchdownReport {
  bool reached = false;
  double t_s = 0.0;        // simulation time
  double track_t_s = 0.0;  // since "coni: tracking"
  double position_error_m = 0.0, speed_mps = 0.0;
  bool on_pad = false, soft = false;
};

// A text coni (or anything but the autopilot) sent, with its arrival.
struct ReceivedText {
  double t_s = 0.0;
  std::uint8_t from_system = 0, from_component = 0, severity = 0;
  std::string text;
};

struct StreamCounts {
  std::uint64_t autopilot_heartbeat = 0, autopilot_imu = 0, attitude = 0, local_odometry = 0, timesync_requests = 0,
                timesync_answers = 0, acks = 0, statustexts = 0, target_imu = 0, odometry = 0, forwarded_heartbeats = 0;
  std::uint64_t imu_samples_withheld = 0, measurements_withheld = 0;  // after the test hooks' stops
};

struct ReceivedCounts {
  std::uint64_t frames = 0, setpoints = 0, setpoints_not_ours = 0, setpoints_non_finite = 0, heartbeats = 0, timesync_requests = 0, timesync_replies = 0,
                commands = 0, statustexts = 0, echoes = 0, other = 0;
};

class VehicleSimulation {
 public:
  // Throws InputError for an invalid config or options.
  VehicleSimulation(const sim::SimulatorConfig& simulator, const AutopilotConfig& autopilot, const VehicleSimOptions& options);

  // A frame received at simulation time t_s (>= time_s(): call advanceTo(t_s) first).
  void receive(const mavlink::Frame& frame, double t_s);
  // Integrates the world in its steps up to t_s, emitting what falls due on the way.
  void advanceTo(double t_s);
  // The UNIX time at simulation time 0 (the localisation's stamps), set when the clock starts.
  void setUnixAtStart_s(double unix_s) { options_.unix_at_start_s = unix_s; }
  // What to send, in order; the queue is emptied.
  std::vector<Outgoing> takeOutgoing();

  double time_s() const { return simulator_.time_s(); }
  double step_s() const { return simulator_.config().step_s; }
  const Autopilot& autopilot() const { return autopilot_; }
  const sim::Simulator& simulator() const { return simulator_; }
  bool held() const { return phase_ == Phase::kHeld; }          // at the start, before setpoints are obeyed
  bool grounded() const { return phase_ == Phase::kGrounded; }  // on the deck, moving with it
  std::optional<double> trackingStart_s() const { return tracking_start_s_; }
  const TouchdownReport& touchdown() const { return touchdown_; }
  // e_true over the counted steps (NaN when none).
  double meanTrueError_m() const;
  double maxTrueError_m() const { return max_true_error_m_; }
  long trueErrorSteps() const { return true_error_steps_; }
  const std::vector<TruthRow>& truth() const { return truth_; }
  const std::vector<ReceivedText>& texts() const { return texts_; }
  const StreamCounts& sent() const { return sent_; }
  const ReceivedCounts& received() const { return received_; }
  // Round trips of the autopilot's TIMESYNC requests that coni answered (s), in arrival order.
  const std::vector<double>& timesyncRoundTrips_s() const { return round_trips_s_; }
  // Setpoint arrival times (s), for their rate.
  const std::vector<double>& setpointTimes_s() const { return setpoint_times_s_; }
  const VehicleSimOptions& options() const { return options_; }

  // The stand-in for PX4's hold: a PD on the true world position towards hold_W_m and on the
  // velocity towards zero, yaw held, through the rate loop's thrust and body rates.
  static mpc::Command holdCommand(const sim::QuadrotorState& quadrotor, const Eigen::Vector3d& hold_W_m, double hold_yaw_rad,
                                  double thrust_max_mps2);

 private:
  enum class Phase { kHeld, kOffboard, kHold, kMotorsOff, kGrounded };
  void worldStep();
  void emit(std::uint8_t system, const OutgoingMessage& message);
  void emitAutopilot();
  void afterStep();
  mpc::Command commandNow();
  void judge(const mpc::RelativeState& truth, double t);

  sim::SimulatorConfig config_;
  VehicleSimOptions options_;
  sim::Simulator simulator_;
  Autopilot autopilot_;
  Phase phase_ = Phase::kHeld;
  bool flew_ = false;
  mpc::RelativeState held_relative_;     // where the quadrotor is held (the start, or where it touched down)
  Eigen::Vector3d hold_W_m_ = Eigen::Vector3d::Zero();
  double hold_yaw_rad_ = 0.0;
  mpc::Command applied_;
  long step_index_ = 0;
  long imu_period_steps_, attitude_period_steps_, odometry_period_steps_, timesync_period_steps_, measurement_period_steps_,
      truth_period_steps_;
  Eigen::Vector3d previous_velocity_W_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d local_origin_W_m_;
  std::optional<double> tracking_start_s_;
  std::optional<double> tracking_end_s_;  // coni's next phase text after tracking
  double true_error_sum_m_ = 0.0, max_true_error_m_ = 0.0;
  long true_error_steps_ = 0;
  TouchdownReport touchdown_;
  std::vector<TruthRow> truth_;
  std::vector<ReceivedText> texts_;
  std::vector<Outgoing> outgoing_;
  StreamCounts sent_;
  ReceivedCounts received_;
  std::vector<double> round_trips_s_, setpoint_times_s_;
};

}  // namespace coni::vehicle_sim
