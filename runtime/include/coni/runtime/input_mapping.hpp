#pragma once
// Every frame coni onboard receives, decoded, checked and converted (px4/wire_frames.hpp), its
// stamp mapped onto the local monotonic clock, or refused and counted by reason
// (docs/onboard-runtime.md#inputs). No I/O and no allocation after construction: a frame and
// its arrival time in, an event out; the caller feeds the controller and the mission.
//
// Time: the autopilot answers TIMESYNC (link::TimesyncClock); the target and the localisation
// do not, so their offsets come from arrival times (link::ArrivalClock's lower envelope), which
// takes stamps in a source's boot time and in UNIX time alike.
#include <array>
#include <cstdint>
#include <optional>
#include <utility>

#include "coni/link/clock.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/runtime/runtime_config.hpp"

namespace coni::runtime {

enum class Refusal {
  kOwnEcho,             // our own frame (system, component) forwarded back
  kWrongSystem,         // a relative state or target IMU from another system (PX4's own ODOMETRY among them)
  kWrongFrame,          // an ODOMETRY not in MAV_FRAME_BODY_FRD
  kNonFinite,
  kNotUnitQuaternion,
  kMissingFields,       // a HIGHRES_IMU without its accelerometer and gyro fields
  kStampNotIncreasing,  // not newer than the newest accepted from its source
  kStampJump,           // a stamp ahead of its source's last by more than the time between their arrivals plus arrival_clock.jump_s
  kStampTooOld,         // describes a time older than the stale limit on arrival
  kNotForUs,            // a command or setpoint for another system, an ACK for another
  kCount
};
const char* refusalName(Refusal refusal);  // "own-echo", "wrong-system", ...

enum class InputKind {
  kRefused, kIgnored, kRelativeState, kTargetImu, kHeartbeat, kCommandAck, kStatustext, kTimesync, kAutopilotImu,
  kAutopilotAttitude
};

// What one frame was.
struct InputEvent {
  InputKind kind = InputKind::kIgnored;
  Refusal refusal = Refusal::kCount;  // for kRefused
  std::optional<mavlink::Timesync> timesync_answer;  // kTimesync: the answer to send the autopilot
};

struct StampedRelativeState {
  double stamp_s = 0.0, arrival_s = 0.0;  // on the monotonic clock
  mpc::RelativeState state;
};
struct StampedImu {
  double stamp_s = 0.0, arrival_s = 0.0;
  mpc::FrameMotion raw;  // beta zero: MAVLink carries none
};

// The messages coni decodes, in the order InputCounts::frames counts them.
struct CountedMessage {
  std::uint32_t id;
  const char* name;
};
inline constexpr std::size_t kMessageKinds = 9;
inline constexpr CountedMessage kCountedMessages[kMessageKinds] = {
    {mavlink::Heartbeat::kId, mavlink::Heartbeat::kName},       {mavlink::SetAttitudeTarget::kId, mavlink::SetAttitudeTarget::kName},
    {mavlink::AttitudeQuaternion::kId, mavlink::AttitudeQuaternion::kName}, {mavlink::HighresImu::kId, mavlink::HighresImu::kName},
    {mavlink::Odometry::kId, mavlink::Odometry::kName},         {mavlink::Timesync::kId, mavlink::Timesync::kName},
    {mavlink::CommandLong::kId, mavlink::CommandLong::kName},   {mavlink::CommandAck::kId, mavlink::CommandAck::kName},
    {mavlink::Statustext::kId, mavlink::Statustext::kName},
};

struct InputCounts {
  // Frames received by message (kCountedMessages' order) and by sender system id.
  std::array<std::array<std::uint64_t, 256>, kMessageKinds> frames{};
  std::array<std::uint64_t, static_cast<std::size_t>(Refusal::kCount)> refused{};
  std::uint64_t relative_states = 0, target_imu_samples = 0, heartbeats = 0, autopilot_imu = 0, autopilot_attitude = 0;
  std::uint64_t ignored = 0;  // frames of other senders that coni does not use (a GCS's HEARTBEAT, ...)
};

class InputMapper {
 public:
  InputMapper(const RuntimeConfig& config, std::uint8_t own_system, std::uint8_t own_component);

  InputEvent handle(const mavlink::Frame& frame, double arrival_s);

  // The newest accepted inputs.
  const std::optional<StampedRelativeState>& relativeState() const { return relative_; }
  const std::optional<StampedImu>& targetImu() const { return imu_; }
  // The paper's input: the moving average of the last imu_filter_window target IMU samples.
  const mpc::FrameMotion& filteredImu() const { return filtered_; }
  const std::optional<mavlink::Heartbeat>& heartbeat() const { return heartbeat_; }
  double heartbeatArrival_s() const { return heartbeat_arrival_s_; }
  const mavlink::CommandAck& lastAck() const { return ack_; }
  const mavlink::Statustext& lastStatustext() const { return statustext_; }
  std::uint8_t lastStatustextSystem() const { return statustext_system_; }
  // The autopilot's quadrotor attitude q_WB (W ENU, B FLU), mapped stamp; logged, not fused:
  // the estimator carries the relative attitude from the localisation.
  const std::optional<double>& autopilotAttitudeStamp_s() const { return attitude_stamp_s_; }
  // Non-finite inputs from the localisation or the target since the last take (the mission aborts on them).
  bool takeNonFiniteRelative() { return std::exchange(non_finite_relative_, false); }
  bool takeNonFiniteImu() { return std::exchange(non_finite_imu_, false); }

  link::TimesyncClock& timesync() { return timesync_; }
  const link::TimesyncClock& timesync() const { return timesync_; }
  const link::ArrivalClock& relativeClock() const { return relative_clock_; }
  const link::ArrivalClock& imuClock() const { return imu_clock_; }
  const InputCounts& counts() const { return counts_; }

 private:
  InputEvent refuse(Refusal refusal);
  InputEvent handleOdometry(const mavlink::Frame& frame, double arrival_s);
  InputEvent handleImu(const mavlink::Frame& frame, double arrival_s);
  void filterImu(const mpc::FrameMotion& raw);

  RuntimeConfig config_;
  std::uint8_t own_system_, own_component_;
  link::TimesyncClock timesync_;
  link::ArrivalClock relative_clock_, imu_clock_;
  // The newest accepted stamp of each, in the source's own time, and its arrival: a stamp from
  // the past, or one far ahead of it, is refused before it reaches its clock, which would take
  // either for a restart of the source and follow it.
  std::optional<double> relative_remote_s_, imu_remote_s_;
  double relative_remote_arrival_s_ = 0.0, imu_remote_arrival_s_ = 0.0;
  std::optional<StampedRelativeState> relative_;
  std::optional<StampedImu> imu_;
  std::optional<mavlink::Heartbeat> heartbeat_;
  double heartbeat_arrival_s_ = 0.0;
  mavlink::CommandAck ack_;
  mavlink::Statustext statustext_;
  std::uint8_t statustext_system_ = 0;
  std::optional<double> attitude_stamp_s_;
  bool non_finite_relative_ = false, non_finite_imu_ = false;
  // The moving average: a ring of the last samples and their sums.
  static constexpr int kMaxWindow = 1000;
  std::array<Eigen::Vector3d, kMaxWindow> ring_force_{}, ring_rate_{};
  int ring_count_ = 0, ring_next_ = 0;
  mpc::FrameMotion filtered_;
  InputCounts counts_;
};

}  // namespace coni::runtime
