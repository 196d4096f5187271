#pragma once
// A small stand-in for PX4, the target and the localisation on one loopback UDP socket, in a
// thread, speaking MAVLink with coni's codec: for the tests of coni onboard's loop. As the
// autopilot (system 1) it sends HEARTBEAT (5 Hz, its armed flag and custom mode), its own NED
// ODOMETRY (which coni must ignore), answers TIMESYNC and ACKs every COMMAND_LONG as PX4 does
// (OFFBOARD accepted; arming refused until setpoints streamed for arm_after_streaming_s, with a
// STATUSTEXT); as the target (system 2) HIGHRES_IMU at 200 Hz in its boot time; as the
// localisation (system 3) body-FRD ODOMETRY at 50 Hz in UNIX time. The quadrotor holds
// `hover_N_m` until coni says `coni: landing`, then goes straight to the pad at 2 m/s and stops.
// It checks every setpoint it receives. After construction nothing in its thread allocates.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "coni/link/clock.hpp"
#include "coni/link/link.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/px4/modes.hpp"
#include "coni/px4/wire_frames.hpp"

namespace coni::test {

class FakeVehicle {
 public:
  explicit FakeVehicle(Eigen::Vector3d hover_N_m) : link_(link::parseLinkUrl("udpin://127.0.0.1:0")), hover_N_m_(hover_N_m) {
    setpoint_times_s.reserve(100000);
    setpoint_thrusts.reserve(100000);
    commands.reserve(64);
  }
  ~FakeVehicle() { stop(); }
  std::uint16_t port() const { return link_.localPort(); }

  void start() {
    running_ = true;
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  // Set before start().
  bool armed = false, offboard = false;       // a pilot already switched (without --arm)
  double arm_after_streaming_s = 0.8;         // PX4 refuses to arm in OFFBOARD before setpoints streamed this long
  std::atomic<bool> localisation_stops_after_tracking{false};  // stale relative state 0.3 s into tracking

  // What it saw (read after stop()).
  std::vector<double> setpoint_times_s;  // arrival, monotonic
  std::vector<float> setpoint_thrusts;
  int bad_setpoints = 0;        // wrong type_mask, target, or a value out of range / non-finite
  int coni_heartbeats = 0, bad_heartbeats = 0;
  std::vector<mavlink::CommandLong> commands;
  double tracking_s = -1.0, landing_s = -1.0, abort_s = -1.0;
  int timesync_answers = 0;
  bool saw_done = false;

 private:
  template <class Message>
  void sendAs(const Message& message, std::uint8_t system) {
    std::uint8_t bytes[mavlink::kMaxFrameBytes];
    const std::size_t n = mavlink::encode(message, {.sequence = sequence_++, .system_id = system, .component_id = 1}, bytes);
    link_.send(std::span<const std::uint8_t>(bytes, n));
  }
  void ack(std::uint16_t command, px4::CommandResult result) {
    mavlink::CommandAck a;
    a.command = command;
    a.result = static_cast<std::uint8_t>(result);
    a.target_system = 1;
    a.target_component = px4::kOnboardComputerComponent;
    sendAs(a, 1);
  }
  void onFrame(const mavlink::Frame& frame, double now) {
    if (frame.header.system_id != 1 || frame.header.component_id != px4::kOnboardComputerComponent) return;
    switch (frame.header.message_id) {
      case mavlink::SetAttitudeTarget::kId: {
        mavlink::SetAttitudeTarget s;
        mavlink::decode(frame, s);
        const bool ok = s.type_mask == px4::kTypeMaskAttitudeIgnore && s.target_system == 1 && s.target_component == 1 &&
                        s.thrust_normalised >= 0.0f && s.thrust_normalised <= 1.0f && std::isfinite(s.body_roll_rate_radps) &&
                        std::isfinite(s.body_pitch_rate_radps) && std::isfinite(s.body_yaw_rate_radps);
        bad_setpoints += !ok;
        if (setpoint_times_s.size() < setpoint_times_s.capacity()) {
          setpoint_times_s.push_back(now);
          setpoint_thrusts.push_back(s.thrust_normalised);
        }
        if (first_setpoint_s_ < 0.0) first_setpoint_s_ = now;
        break;
      }
      case mavlink::Heartbeat::kId: {
        mavlink::Heartbeat h;
        mavlink::decode(frame, h);
        ++coni_heartbeats;
        bad_heartbeats += h.type != px4::kTypeOnboardController || h.autopilot != px4::kAutopilotInvalid;
        break;
      }
      case mavlink::CommandLong::kId: {
        mavlink::CommandLong c;
        mavlink::decode(frame, c);
        if (commands.size() < commands.capacity()) commands.push_back(c);
        if (c.command == px4::kCommandDoSetMode) {
          offboard = c.param1 == 1.0f && c.param2 == 6.0f;
          ack(c.command, px4::CommandResult::kAccepted);
          ack(c.command, px4::CommandResult::kAccepted);  // PX4 may ACK a mode change twice
        } else if (c.command == px4::kCommandComponentArmDisarm && c.param1 == 1.0f) {
          if (first_setpoint_s_ >= 0.0 && now - first_setpoint_s_ >= arm_after_streaming_s) {
            armed = true;
            ack(c.command, px4::CommandResult::kAccepted);
          } else {
            ack(c.command, px4::CommandResult::kTemporarilyRejected);
            mavlink::Statustext t;
            t.severity = px4::kSeverityCritical;
            std::strncpy(t.text.data(), "Arming denied: offboard not yet streaming", t.text.size());
            sendAs(t, 1);
          }
        } else if (c.command == px4::kCommandComponentArmDisarm) {
          armed = false;
          ack(c.command, px4::CommandResult::kAccepted);
        }
        break;
      }
      case mavlink::Timesync::kId: {
        mavlink::Timesync t;
        mavlink::decode(frame, t);
        if (t.tc1_ns == 0) {
          mavlink::Timesync reply;
          reply.tc1_ns = static_cast<std::int64_t>((now - boot_s_) * 1e9);
          reply.ts1_ns = t.ts1_ns;
          sendAs(reply, 1);
          ++timesync_answers;
        }
        break;
      }
      case mavlink::Statustext::kId: {
        mavlink::Statustext t;
        mavlink::decode(frame, t);
        const char* text = t.text.data();
        if (std::strncmp(text, "coni: tracking", 14) == 0) tracking_s = now;
        if (std::strncmp(text, "coni: landing", 13) == 0) landing_s = now;
        if (std::strncmp(text, "coni: abort", 11) == 0) abort_s = now;
        if (std::strncmp(text, "coni: done", 10) == 0) saw_done = true;
        break;
      }
      default:
        break;
    }
  }
  void run() {
    const double start = link::monotonicNow_s();
    boot_s_ = start - 12.0;  // the autopilot booted 12 s ago
    const double target_boot_s = start - 40.0;  // the target 40 s ago
    double next_heartbeat = start, next_odometry = start, next_imu = start, next_px4 = start;
    Eigen::Vector3d p = hover_N_m_;
    double last = start;
    std::uint8_t buffer[2048];
    while (running_) {
      const double now = link::monotonicNow_s();
      for (std::size_t n; (n = link_.receive(buffer)) > 0;)
        parser_.feed(std::span<const std::uint8_t>(buffer, n), [&](const mavlink::Frame& f) { onFrame(f, now); });
      // The quadrotor: to the pad at 2 m/s once coni lands.
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      if (landing_s >= 0.0) {
        const Eigen::Vector3d pad(0.0, 0.0, 0.03);
        const Eigen::Vector3d to = pad - p;
        if (to.norm() > 1e-3) {
          v = 2.0 * to.normalized();
          p += std::min(to.norm(), 2.0 * (now - last)) * to.normalized();
        }
      }
      last = now;
      if (now >= next_heartbeat) {
        mavlink::Heartbeat h;
        h.type = px4::kTypeQuadrotor;
        h.autopilot = px4::kAutopilotPx4;
        h.base_mode = px4::kModeFlagCustomModeEnabled | (armed ? px4::kModeFlagSafetyArmed : 0);
        h.custom_mode = px4::customMode(offboard ? px4::MainMode::kOffboard : px4::MainMode::kPosition);
        sendAs(h, 1);
        next_heartbeat += 0.2;
      }
      const bool localisation_stopped = localisation_stops_after_tracking && tracking_s >= 0.0 && now > tracking_s + 0.3;
      if (now >= next_odometry) {
        if (!localisation_stopped) {
          mpc::RelativeState s;
          s.p_N_m = p;
          s.v_N_mps = v;
          const double unix_s = now + 1.75e9;  // the localisation stamps in UNIX time
          sendAs(px4::odometryFromRelativeState(s, static_cast<std::uint64_t>((unix_s - 0.005) * 1e6)), 3);
        }
        next_odometry += 0.02;
      }
      if (now >= next_imu) {
        sendAs(px4::highresImuFromFlu({0.0, 0.0, 9.81}, Eigen::Vector3d::Zero(), static_cast<std::uint64_t>((now - 0.001 - target_boot_s) * 1e6)), 2);
        next_imu += 0.005;
      }
      if (now >= next_px4) {
        // PX4's own ODOMETRY in local NED: not the relative state.
        mavlink::Odometry own = px4::odometryFromRelativeState(mpc::RelativeState{}, static_cast<std::uint64_t>((now - boot_s_) * 1e6));
        own.frame_id = own.child_frame_id = 1;
        sendAs(own, 1);
        next_px4 += 1.0 / 30.0;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    // What coni sent last (its final STATUSTEXT) may still wait in the socket.
    const double now = link::monotonicNow_s();
    for (std::size_t n; (n = link_.receive(buffer)) > 0;)
      parser_.feed(std::span<const std::uint8_t>(buffer, n), [&](const mavlink::Frame& f) { onFrame(f, now); });
  }

  link::Link link_;
  mavlink::Parser parser_;
  Eigen::Vector3d hover_N_m_;
  std::uint8_t sequence_ = 0;
  std::atomic<bool> running_{false};
  std::thread thread_;
  double boot_s_ = 0.0;
  double first_setpoint_s_ = -1.0;
};

}  // namespace coni::test
