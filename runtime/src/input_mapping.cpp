#include "coni/runtime/input_mapping.hpp"

#include "coni/px4/modes.hpp"
#include "coni/px4/wire_frames.hpp"

namespace coni::runtime {
namespace {

constexpr const char* kRefusalNames[] = {"own-echo", "wrong-system", "wrong-frame", "non-finite", "not-unit-quaternion",
                                         "missing-fields", "stamp-not-increasing", "stamp-jump", "stamp-too-old", "not-for-us"};
static_assert(std::size(kRefusalNames) == static_cast<std::size_t>(Refusal::kCount));

std::size_t messageIndex(std::uint32_t id) {
  for (std::size_t i = 0; i < kMessageKinds; ++i)
    if (kCountedMessages[i].id == id) return i;
  return kMessageKinds;
}

constexpr double kMicroseconds_s = 1e-6;

}  // namespace

const char* refusalName(Refusal refusal) {
  const auto i = static_cast<std::size_t>(refusal);
  return i < std::size(kRefusalNames) ? kRefusalNames[i] : "unknown";
}

InputMapper::InputMapper(const RuntimeConfig& config, std::uint8_t own_system, std::uint8_t own_component)
    : config_(config),
      own_system_(own_system),
      own_component_(own_component),
      timesync_(config.timesync),
      relative_clock_(config.arrival_clock),
      imu_clock_(config.arrival_clock) {
  validateConfig(config_);
}

InputEvent InputMapper::refuse(Refusal refusal) {
  ++counts_.refused[static_cast<std::size_t>(refusal)];
  InputEvent event;
  event.kind = InputKind::kRefused;
  event.refusal = refusal;
  return event;
}

InputEvent InputMapper::handle(const mavlink::Frame& frame, double arrival_s) {
  const mavlink::FrameHeader& h = frame.header;
  const std::size_t index = messageIndex(h.message_id);
  if (index < kMessageKinds) ++counts_.frames[index][h.system_id];
  if (h.system_id == own_system_ && h.component_id == own_component_) return refuse(Refusal::kOwnEcho);
  const bool from_autopilot = h.system_id == config_.systems.autopilot && h.component_id == px4::kAutopilotComponent;
  InputEvent event;
  switch (h.message_id) {
    case mavlink::Odometry::kId:
      return handleOdometry(frame, arrival_s);
    case mavlink::HighresImu::kId:
      if (h.system_id == config_.systems.target) return handleImu(frame, arrival_s);
      if (from_autopilot) {
        // The quadrotor's own IMU: the estimator models the relative motion from the target's
        // IMU and the commands, so it is counted, not fused.
        ++counts_.autopilot_imu;
        event.kind = InputKind::kAutopilotImu;
        return event;
      }
      return refuse(Refusal::kWrongSystem);
    case mavlink::AttitudeQuaternion::kId: {
      if (!from_autopilot) return refuse(Refusal::kWrongSystem);
      mavlink::AttitudeQuaternion attitude;
      mavlink::decode(frame, attitude);
      ++counts_.autopilot_attitude;
      attitude_stamp_s_ = timesync_.toLocal_s(attitude.time_boot_ms * 1e-3);
      event.kind = InputKind::kAutopilotAttitude;
      return event;
    }
    case mavlink::Heartbeat::kId: {
      if (!from_autopilot) {
        ++counts_.ignored;
        return event;
      }
      mavlink::Heartbeat heartbeat;
      mavlink::decode(frame, heartbeat);
      heartbeat_ = heartbeat;
      heartbeat_arrival_s_ = arrival_s;
      ++counts_.heartbeats;
      event.kind = InputKind::kHeartbeat;
      return event;
    }
    case mavlink::Timesync::kId: {
      if (!from_autopilot) {
        ++counts_.ignored;
        return event;
      }
      mavlink::Timesync timesync;
      mavlink::decode(frame, timesync);
      event.kind = InputKind::kTimesync;
      event.timesync_answer = timesync_.receive(timesync, arrival_s, h.system_id, h.component_id);
      return event;
    }
    case mavlink::CommandAck::kId: {
      if (!from_autopilot) return refuse(Refusal::kWrongSystem);
      mavlink::CommandAck ack;
      mavlink::decode(frame, ack);
      // target_system is an extension: 0 when the sender leaves it out.
      if (ack.target_system != 0 && ack.target_system != own_system_) return refuse(Refusal::kNotForUs);
      if (ack.target_component != 0 && ack.target_component != own_component_) return refuse(Refusal::kNotForUs);
      ack_ = ack;
      event.kind = InputKind::kCommandAck;
      return event;
    }
    case mavlink::Statustext::kId:
      mavlink::decode(frame, statustext_);
      statustext_system_ = h.system_id;
      event.kind = InputKind::kStatustext;
      return event;
    default:
      // SET_ATTITUDE_TARGET, COMMAND_LONG of another sender: not coni's to obey.
      return refuse(Refusal::kNotForUs);
  }
}

InputEvent InputMapper::handleOdometry(const mavlink::Frame& frame, double arrival_s) {
  // PX4's own ODOMETRY (system 1, local NED) is not the relative state.
  if (frame.header.system_id != config_.systems.localisation) return refuse(Refusal::kWrongSystem);
  mavlink::Odometry odometry;
  mavlink::decode(frame, odometry);
  mpc::RelativeState state;
  switch (px4::relativeStateFromOdometry(odometry, state)) {
    case px4::OdometryCheck::kOk: break;
    case px4::OdometryCheck::kWrongFrame: return refuse(Refusal::kWrongFrame);
    case px4::OdometryCheck::kNonFinite: non_finite_relative_ = true; return refuse(Refusal::kNonFinite);
    case px4::OdometryCheck::kNotUnitQuaternion: return refuse(Refusal::kNotUnitQuaternion);
  }
  const double remote_s = static_cast<double>(odometry.time_usec) * kMicroseconds_s;
  if (relative_remote_s_ && remote_s <= *relative_remote_s_) return refuse(Refusal::kStampNotIncreasing);
  if (relative_remote_s_ && remote_s - *relative_remote_s_ > arrival_s - relative_remote_arrival_s_ + config_.arrival_clock.jump_s)
    return refuse(Refusal::kStampJump);
  relative_clock_.observe(remote_s, arrival_s);
  const double stamp_s = relative_clock_.toLocal_s(remote_s);
  if (relative_ && stamp_s <= relative_->stamp_s) return refuse(Refusal::kStampNotIncreasing);
  if (arrival_s - stamp_s > config_.stale.relative_state_s) return refuse(Refusal::kStampTooOld);
  relative_ = StampedRelativeState{stamp_s, arrival_s, state};
  relative_remote_s_ = remote_s;
  relative_remote_arrival_s_ = arrival_s;
  ++counts_.relative_states;
  InputEvent event;
  event.kind = InputKind::kRelativeState;
  return event;
}

InputEvent InputMapper::handleImu(const mavlink::Frame& frame, double arrival_s) {
  mavlink::HighresImu imu;
  mavlink::decode(frame, imu);
  mpc::FrameMotion raw;
  switch (px4::frameMotionFromHighresImu(imu, raw)) {
    case px4::ImuCheck::kOk: break;
    case px4::ImuCheck::kMissingFields: return refuse(Refusal::kMissingFields);
    case px4::ImuCheck::kNonFinite: non_finite_imu_ = true; return refuse(Refusal::kNonFinite);
  }
  const double remote_s = static_cast<double>(imu.time_usec) * kMicroseconds_s;
  if (imu_remote_s_ && remote_s <= *imu_remote_s_) return refuse(Refusal::kStampNotIncreasing);
  if (imu_remote_s_ && remote_s - *imu_remote_s_ > arrival_s - imu_remote_arrival_s_ + config_.arrival_clock.jump_s)
    return refuse(Refusal::kStampJump);
  imu_clock_.observe(remote_s, arrival_s);
  const double stamp_s = imu_clock_.toLocal_s(remote_s);
  if (imu_ && stamp_s <= imu_->stamp_s) return refuse(Refusal::kStampNotIncreasing);
  if (arrival_s - stamp_s > config_.stale.target_imu_s) return refuse(Refusal::kStampTooOld);
  imu_ = StampedImu{stamp_s, arrival_s, raw};
  imu_remote_s_ = remote_s;
  imu_remote_arrival_s_ = arrival_s;
  filterImu(raw);
  ++counts_.target_imu_samples;
  InputEvent event;
  event.kind = InputKind::kTargetImu;
  return event;
}

void InputMapper::filterImu(const mpc::FrameMotion& raw) {
  const int window = config_.imu_filter_window;
  ring_force_[static_cast<std::size_t>(ring_next_)] = raw.specific_force_N_mps2;
  ring_rate_[static_cast<std::size_t>(ring_next_)] = raw.rate_N_radps;
  ring_next_ = (ring_next_ + 1) % window;
  if (ring_count_ < window) ++ring_count_;
  // Summed afresh (at most a thousand vectors): no running sum to drift.
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), rate = Eigen::Vector3d::Zero();
  for (int i = 0; i < ring_count_; ++i) {
    force += ring_force_[static_cast<std::size_t>(i)];
    rate += ring_rate_[static_cast<std::size_t>(i)];
  }
  filtered_.specific_force_N_mps2 = force / ring_count_;
  filtered_.rate_N_radps = rate / ring_count_;
  filtered_.angular_accel_N_radps2.setZero();
}

}  // namespace coni::runtime
