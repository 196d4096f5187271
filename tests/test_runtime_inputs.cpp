// coni onboard's input mapping (runtime/input_mapping.hpp): what it accepts is converted by
// px4/wire_frames.hpp and stamped on the monotonic clock through the link's clocks; what it
// refuses (another system's ODOMETRY, PX4's own NED ODOMETRY, a wrong frame, NaN, a quaternion
// off unit norm, a stamp from the past, an own echo, garbage) is counted by reason.
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/px4/modes.hpp"
#include "coni/px4/wire_frames.hpp"
#include "coni/runtime/input_mapping.hpp"

namespace {

using namespace coni;
using namespace coni::runtime;

// A message as the frame a parser hands out.
template <class Message>
mavlink::Frame frameOf(const Message& message, std::uint8_t system, std::uint8_t component = 1) {
  std::uint8_t bytes[mavlink::kMaxFrameBytes];
  const std::size_t n = mavlink::encode(message, {.sequence = 0, .system_id = system, .component_id = component}, bytes);
  mavlink::Parser parser;
  mavlink::Frame out;
  int frames = 0;
  parser.feed(std::span<const std::uint8_t>(bytes, n), [&](const mavlink::Frame& f) {
    out = f;
    ++frames;
  });
  EXPECT_EQ(frames, 1);
  return out;
}

mpc::RelativeState someState() {
  mpc::RelativeState s;
  s.p_N_m = {-1.0, 0.2, 1.5};
  s.v_N_mps = {0.3, -0.1, 0.05};
  s.q_NB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  return s;
}

std::uint64_t refused(const InputMapper& m, Refusal r) { return m.counts().refused[static_cast<std::size_t>(r)]; }

TEST(InputMapping, TheRelativeOdometryFromTheLocalisationIsConvertedToN) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  const mpc::RelativeState truth = someState();
  const InputEvent e = mapper.handle(frameOf(px4::odometryFromRelativeState(truth, 5'000'000), 3), 10.0);
  ASSERT_EQ(e.kind, InputKind::kRelativeState);
  const mpc::RelativeState& got = mapper.relativeState()->state;
  EXPECT_LT((got.p_N_m - truth.p_N_m).norm(), 1e-6);  // float on the wire
  EXPECT_LT((got.v_N_mps - truth.v_N_mps).norm(), 1e-6);
  EXPECT_LT(got.q_NB.angularDistance(truth.q_NB), 1e-6);
  EXPECT_EQ(mapper.counts().frames[4][3], 1u);  // ODOMETRY from system 3
}

TEST(InputMapping, WrongSystemsFramesNaNAndBadQuaternionsAreRefusedAndCounted) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  const mpc::RelativeState s = someState();
  double t = 10.0;
  // PX4's own ODOMETRY in local NED, from system 1: not the relative state.
  mavlink::Odometry px4_own = px4::odometryFromRelativeState(s, 1000);
  px4_own.frame_id = px4_own.child_frame_id = 1;  // MAV_FRAME_LOCAL_NED
  EXPECT_EQ(mapper.handle(frameOf(px4_own, 1), t).refusal, Refusal::kWrongSystem);
  // A body-FRD ODOMETRY from a system that is not the localisation.
  EXPECT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(s, 1000), 7), t).refusal, Refusal::kWrongSystem);
  // The localisation in the wrong frame.
  EXPECT_EQ(mapper.handle(frameOf(px4_own, 3), t).refusal, Refusal::kWrongFrame);
  mavlink::Odometry nan = px4::odometryFromRelativeState(s, 1000);
  nan.x_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(mapper.handle(frameOf(nan, 3), t).refusal, Refusal::kNonFinite);
  EXPECT_TRUE(mapper.takeNonFiniteRelative());
  EXPECT_FALSE(mapper.takeNonFiniteRelative());  // taken
  mavlink::Odometry long_q = px4::odometryFromRelativeState(s, 1000);
  for (float& c : long_q.q) c *= 1.01f;
  EXPECT_EQ(mapper.handle(frameOf(long_q, 3), t).refusal, Refusal::kNotUnitQuaternion);
  // A target IMU from another system, and one without its gyro fields.
  const mavlink::HighresImu imu = px4::highresImuFromFlu({0, 0, 9.81}, {0, 0, 0.1}, 1000);
  EXPECT_EQ(mapper.handle(frameOf(imu, 9), t).refusal, Refusal::kWrongSystem);
  mavlink::HighresImu partial = imu;
  partial.fields_updated = 0x07;
  EXPECT_EQ(mapper.handle(frameOf(partial, 2), t).refusal, Refusal::kMissingFields);
  mavlink::HighresImu nan_imu = imu;
  nan_imu.zgyro_radps = std::numeric_limits<float>::infinity();
  EXPECT_EQ(mapper.handle(frameOf(nan_imu, 2), t).refusal, Refusal::kNonFinite);
  EXPECT_TRUE(mapper.takeNonFiniteImu());
  // Our own HEARTBEAT forwarded back by PX4 (system 1, component 191).
  EXPECT_EQ(mapper.handle(frameOf(mavlink::Heartbeat{}, 1, px4::kOnboardComputerComponent), t).refusal, Refusal::kOwnEcho);
  // Someone else's setpoint or command.
  EXPECT_EQ(mapper.handle(frameOf(mavlink::SetAttitudeTarget{}, 255, 190), t).refusal, Refusal::kNotForUs);
  EXPECT_FALSE(mapper.relativeState().has_value());
  EXPECT_FALSE(mapper.targetImu().has_value());
  for (Refusal r : {Refusal::kWrongFrame, Refusal::kNotUnitQuaternion, Refusal::kMissingFields, Refusal::kOwnEcho, Refusal::kNotForUs})
    EXPECT_EQ(refused(mapper, r), 1u) << refusalName(r);
  EXPECT_EQ(refused(mapper, Refusal::kWrongSystem), 3u);
  EXPECT_EQ(refused(mapper, Refusal::kNonFinite), 2u);
}

TEST(InputMapping, GarbageNeverReachesTheMapperAndIsCountedByTheParser) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  mavlink::Parser parser;
  std::vector<std::uint8_t> bytes(300);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>((i * 7919u + 13u) & 0xFF);
  bytes[5] = mavlink::kMagicV2;  // a magic that starts no valid frame
  int frames = 0;
  parser.feed(bytes, [&](const mavlink::Frame& f) {
    ++frames;
    mapper.handle(f, 1.0);
  });
  EXPECT_EQ(frames, 0);
  EXPECT_GT(parser.stats().garbage_bytes, 0u);
  EXPECT_FALSE(mapper.relativeState().has_value());
}

// Stamps in UNIX time (localisation) and in the target's boot time (its IMU) land on the
// monotonic clock within the latency's spread, and a stamp from the past is refused.
TEST(InputMapping, StampsInUnixAndBootTimeMapOntoTheMonotonicClockAndThePastIsRefused) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  const double unix_offset_s = 1.8e9 - 1000.0;  // UNIX time = monotonic + this
  const double boot_offset_s = -950.0;          // the target booted 950 s after our clock's origin
  const double latency_min_s = 0.004, latency_spread_s = 0.006;
  for (int i = 0; i < 400; ++i) {
    const double t = 1000.0 + 0.01 * i;  // the time the inputs describe, monotonic
    const double latency = latency_min_s + latency_spread_s * (0.5 + 0.5 * std::sin(1.7 * i));
    const auto unix_us = static_cast<std::uint64_t>(std::llround((t + unix_offset_s) * 1e6));
    const auto boot_us = static_cast<std::uint64_t>(std::llround((t + boot_offset_s) * 1e6));
    ASSERT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(someState(), unix_us), 3), t + latency).kind,
              InputKind::kRelativeState);
    ASSERT_EQ(mapper.handle(frameOf(px4::highresImuFromFlu({0, 0, 9.81}, {0, 0, 0}, boot_us), 2), t + latency).kind,
              InputKind::kTargetImu);
    if (i >= 100) {
      // The lower envelope maps a stamp to its time plus the window's smallest latency, at
      // most latency_min + the spread late; UNIX seconds as doubles resolve to 0.25 us.
      EXPECT_NEAR(mapper.relativeState()->stamp_s - t, latency_min_s, latency_spread_s / 2 + 1e-6);
      EXPECT_NEAR(mapper.targetImu()->stamp_s - t, latency_min_s, latency_spread_s / 2 + 1e-6);
    }
  }
  EXPECT_TRUE(mapper.relativeClock().valid());
  EXPECT_TRUE(mapper.imuClock().valid());
  EXPECT_NEAR(mapper.relativeClock().offset_s(), -unix_offset_s, 0.011);
  // 50 ms back: no reset of the clock (below its 0.5 s jump), and older than the newest.
  const double t = 1000.0 + 0.01 * 400;
  const auto past_us = static_cast<std::uint64_t>(std::llround((t - 0.05 + unix_offset_s) * 1e6));
  EXPECT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(someState(), past_us), 3), t).refusal, Refusal::kStampNotIncreasing);
  EXPECT_EQ(refused(mapper, Refusal::kStampNotIncreasing), 1u);
  // 5 s back (a stale frame well past the clock's 0.5 s jump) and 100 s ahead (a corrupt stamp):
  // both refused before they reach the clock, which would have taken either for a restart and
  // then found every true stamp old; the clock keeps its offset and the next true stamp passes.
  const auto far_past_us = static_cast<std::uint64_t>(std::llround((t - 5.0 + unix_offset_s) * 1e6));
  EXPECT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(someState(), far_past_us), 3), t).refusal,
            Refusal::kStampNotIncreasing);
  const auto ahead_us = static_cast<std::uint64_t>(std::llround((t + 100.0 + unix_offset_s) * 1e6));
  EXPECT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(someState(), ahead_us), 3), t).refusal, Refusal::kStampJump);
  EXPECT_EQ(mapper.relativeClock().resets(), 0u);
  const auto next_us = static_cast<std::uint64_t>(std::llround((t + unix_offset_s) * 1e6));
  EXPECT_EQ(mapper.handle(frameOf(px4::odometryFromRelativeState(someState(), next_us), 3), t + 0.005).kind, InputKind::kRelativeState);
  // The moving average of a constant IMU is that IMU.
  EXPECT_NEAR(mapper.filteredImu().specific_force_N_mps2.z(), 9.81, 1e-5);
}

// The autopilot's clock through TIMESYNC: its request is answered (tc1 our time), our
// requests' replies give its offset.
TEST(InputMapping, TimesyncWithTheAutopilotAnswersAndConverges) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  mavlink::Timesync request;
  request.ts1_ns = 123456789;
  const InputEvent answer = mapper.handle(frameOf(request, 1, 1), 50.0);
  ASSERT_EQ(answer.kind, InputKind::kTimesync);
  ASSERT_TRUE(answer.timesync_answer.has_value());
  EXPECT_EQ(answer.timesync_answer->ts1_ns, 123456789);
  EXPECT_NE(answer.timesync_answer->tc1_ns, 0);
  const double autopilot_boot_s = 30.0;  // our monotonic time when the autopilot booted
  for (int i = 0; i < 20; ++i) {
    const double now = 60.0 + 0.1 * i;
    const std::optional<mavlink::Timesync> ours = mapper.timesync().request(now, 1, 1);
    ASSERT_TRUE(ours.has_value());
    mavlink::Timesync reply;
    reply.ts1_ns = ours->ts1_ns;
    reply.tc1_ns = static_cast<std::int64_t>(std::llround((now + 0.001 - autopilot_boot_s) * 1e9));
    EXPECT_EQ(mapper.handle(frameOf(reply, 1, 1), now + 0.002).kind, InputKind::kTimesync);
  }
  EXPECT_TRUE(mapper.timesync().converged());
  EXPECT_NEAR(mapper.timesync().offset_s(), autopilot_boot_s, 1e-6);  // a symmetric 1 ms each way
  // A TIMESYNC from another system is not the autopilot's clock.
  EXPECT_EQ(mapper.handle(frameOf(request, 2, 1), 62.0).kind, InputKind::kIgnored);
}

TEST(InputMapping, AnAckForAnotherSystemIsNotOurs) {
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  mavlink::CommandAck ack;
  ack.command = px4::kCommandComponentArmDisarm;
  ack.target_system = 255;
  ack.target_component = 190;
  EXPECT_EQ(mapper.handle(frameOf(ack, 1, 1), 1.0).refusal, Refusal::kNotForUs);
  ack.target_system = 1;
  ack.target_component = px4::kOnboardComputerComponent;
  EXPECT_EQ(mapper.handle(frameOf(ack, 1, 1), 1.0).kind, InputKind::kCommandAck);
  EXPECT_EQ(mapper.handle(frameOf(ack, 2, 1), 1.0).refusal, Refusal::kWrongSystem);  // only the autopilot's ACKs count
}

}  // namespace

namespace {

// Frames of the nine messages with random payloads from random senders: whatever the mapping
// accepts is finite, a unit quaternion and increasing in time; every frame is counted once, as
// accepted, ignored or refused.
TEST(InputMapping, RandomPayloadsNeverGiveANonFiniteOrOutOfOrderInput) {
  using namespace coni;
  using namespace coni::runtime;
  InputMapper mapper(RuntimeConfig{}, 1, px4::kOnboardComputerComponent);
  std::mt19937_64 rng(20261220);
  std::uniform_int_distribution<int> byte(0, 255), message(0, static_cast<int>(kMessageKinds) - 1), system(1, 4);
  double last_relative = -1e300, last_imu = -1e300;
  std::uint64_t events = 0;
  for (int i = 0; i < 20000; ++i) {
    mavlink::Frame frame;
    frame.header.message_id = kCountedMessages[message(rng)].id;
    frame.header.system_id = static_cast<std::uint8_t>(system(rng));
    frame.header.component_id = byte(rng) < 200 ? 1 : static_cast<std::uint8_t>(byte(rng));
    frame.header.payload_length = static_cast<std::uint8_t>(mavlink::findMessage(frame.header.message_id)->full_length);
    for (std::size_t k = 0; k < frame.header.payload_length; ++k) frame.payload[k] = static_cast<std::uint8_t>(byte(rng));
    // Half the ODOMETRY and IMU frames well formed with random stamps (some from the past), so
    // that some pass the checks and the stamps are tested.
    const auto stamp_us = static_cast<std::uint64_t>(1e6 * (1000.0 + 0.001 * i) + 1000.0 * (byte(rng) - 200));
    if (frame.header.message_id == mavlink::Odometry::kId && byte(rng) < 128) {
      mpc::RelativeState s;
      s.p_N_m = {byte(rng) / 100.0, -1.0, 1.0};
      frame = frameOf(px4::odometryFromRelativeState(s, stamp_us), frame.header.system_id, frame.header.component_id);
    }
    if (frame.header.message_id == mavlink::HighresImu::kId && byte(rng) < 128)
      frame = frameOf(px4::highresImuFromFlu({0.0, 0.0, byte(rng) / 10.0}, {0.0, 0.0, 0.1}, stamp_us), frame.header.system_id,
                      frame.header.component_id);
    const double arrival = 1000.0 + 0.001 * i;
    const InputEvent e = mapper.handle(frame, arrival);
    ++events;
    if (e.kind == InputKind::kRelativeState) {
      const StampedRelativeState& r = *mapper.relativeState();
      EXPECT_TRUE(r.state.p_N_m.allFinite() && r.state.v_N_mps.allFinite());
      EXPECT_NEAR(r.state.q_NB.norm(), 1.0, 1e-9);
      EXPECT_GT(r.stamp_s, last_relative);
      last_relative = r.stamp_s;
    }
    if (e.kind == InputKind::kTargetImu) {
      const StampedImu& s = *mapper.targetImu();
      EXPECT_TRUE(s.raw.specific_force_N_mps2.allFinite() && s.raw.rate_N_radps.allFinite());
      EXPECT_GT(s.stamp_s, last_imu);
      last_imu = s.stamp_s;
    }
  }
  std::uint64_t counted = 0;
  for (const auto& by_system : mapper.counts().frames)
    for (std::uint64_t n : by_system) counted += n;
  EXPECT_EQ(counted, events);
  EXPECT_GT(mapper.counts().relative_states, 100u);  // the well-formed ones from system 3 that were not from the past
  EXPECT_GT(mapper.counts().target_imu_samples, 100u);
  EXPECT_GT(mapper.counts().refused[static_cast<std::size_t>(Refusal::kStampNotIncreasing)], 100u);
}

}  // namespace
