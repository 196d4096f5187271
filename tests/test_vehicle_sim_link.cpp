// The vehicle simulator on a loopback UDP link in wall-clock time (vehicle_sim/runner.hpp):
// the test is the peer, decoding what arrives with coni's codec and playing a trivial offboard
// controller. Each test runs a few seconds of wall clock; rates are asserted with the slack a
// shared machine's scheduling needs, counts of what the simulation itself decides exactly.
#include <poll.h>

#include <cmath>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "coni/common/physics.hpp"
#include "coni/link/clock.hpp"
#include "coni/link/link.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/px4/wire_frames.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/vehicle_sim/runner.hpp"

namespace coni::vehicle_sim {
namespace {

constexpr std::uint8_t kConiComponent = px4::kOnboardComputerComponent;

// The peer: a udpin socket on a free loopback port, and the vehicle simulator's udpout to it.
struct Peer {
  link::Link socket{link::parseLinkUrl("udpin://127.0.0.1:0")};
  mavlink::Parser parser;
  std::uint8_t sequence = 0;
  std::map<std::pair<int, std::uint32_t>, std::vector<double>> arrivals;  // (system, id) -> arrival times, component 1
  std::map<std::pair<int, int>, int> from_other_components;              // (system, component) -> frames
  std::vector<mavlink::HighresImu> target_imu;
  std::vector<mavlink::Odometry> relative, local;
  std::vector<mavlink::CommandAck> acks;
  std::vector<mavlink::Timesync> timesync_requests;

  std::string url() const { return "udpout://127.0.0.1:" + std::to_string(socket.localPort()); }

  template <class Message>
  void send(const Message& message) {
    std::uint8_t frame[mavlink::kMaxFrameBytes];
    const std::size_t size = mavlink::encode(message, {.sequence = sequence++, .system_id = 1, .component_id = kConiComponent}, frame);
    socket.send(std::span<const std::uint8_t>(frame, size));
  }

  // Reads what waits, for up to wait_s.
  void receive(double wait_s, double t0) {
    pollfd fd{socket.fd(), POLLIN, 0};
    poll(&fd, 1, static_cast<int>(wait_s * 1e3));
    std::uint8_t buffer[65536];
    while (const std::size_t size = socket.receive(buffer)) {
      const double t = link::monotonicNow_s() - t0;
      parser.feed(std::span<const std::uint8_t>(buffer, size), [&](const mavlink::Frame& frame) {
        if (frame.header.component_id == px4::kAutopilotComponent)
          arrivals[{frame.header.system_id, frame.header.message_id}].push_back(t);
        else
          ++from_other_components[{frame.header.system_id, frame.header.component_id}];
        mavlink::HighresImu imu;
        mavlink::Odometry odometry;
        mavlink::CommandAck ack;
        mavlink::Timesync timesync;
        if (mavlink::decode(frame, imu) && frame.header.system_id == kTargetSystem) target_imu.push_back(imu);
        if (mavlink::decode(frame, odometry)) (frame.header.system_id == kLocalisationSystem ? relative : local).push_back(odometry);
        if (mavlink::decode(frame, ack)) acks.push_back(ack);
        if (mavlink::decode(frame, timesync) && timesync.tc1_ns == 0) {
          timesync_requests.push_back(timesync);
          mavlink::Timesync answer;  // as coni answers the autopilot: tc1 its own clock, ts1 echoed
          answer.tc1_ns = static_cast<std::int64_t>(link::monotonicNow_s() * 1e9);
          answer.ts1_ns = timesync.ts1_ns;
          answer.target_system = 1;
          answer.target_component = 1;
          send(answer);
        }
      });
    }
  }

  double rate_hz(int system, std::uint32_t id, double from_s, double to_s) const {
    const auto it = arrivals.find({system, id});
    if (it == arrivals.end()) return 0.0;
    int n = 0;
    for (double t : it->second) n += t >= from_s && t < to_s;
    return n / (to_s - from_s);
  }
};

TEST(VehicleSimLink, StreamsTheThreeSystemsOnLoopbackAndFliesAndFailsOverATrivialController) {
  Peer peer;
  AutopilotConfig autopilot;
  autopilot.arming_refused_after_boot_s = 0.5;  // short, so that the flight fits in seconds
  VehicleSimOptions options;
  options.start_N_m = {-1.0, 0.0, 1.5};
  const mpc::FixedPointWindow point(options.start_N_m);
  options.reference = &point;
  const sim::SimulatorConfig config = sim::loadSimulatorConfig("paper", "", {});
  VehicleSimulation simulation(config, autopilot, options);
  link::Link link(link::parseLinkUrl(peer.url()));
  RunOptions run_options;
  run_options.duration_s = 5.0;
  RunStats stats;
  const double t0 = link::monotonicNow_s();
  std::thread runner([&] { stats = run(simulation, link, run_options, nullptr); });

  // The controller: hover thrust and zero rates at 100 Hz from the start, OFFBOARD and arming
  // after 1.1 s of them, silent from 3.6 s.
  mpc::Command hover;
  const mavlink::SetAttitudeTarget setpoint = px4::setpointFromCommand(hover, config.vehicle.hover_throttle, 0, 1, 1);
  bool commanded = false, heartbeat_sent = false;
  double next_setpoint = 0.0;
  while (link::monotonicNow_s() - t0 < run_options.duration_s + 0.2) {
    const double t = link::monotonicNow_s() - t0;
    if (t < 3.6 && t >= next_setpoint) {
      peer.send(setpoint);
      next_setpoint += 0.01;
    }
    if (!heartbeat_sent && t >= 0.2) {
      mavlink::Heartbeat heartbeat;
      heartbeat.type = px4::kTypeOnboardController;
      heartbeat.autopilot = px4::kAutopilotInvalid;
      peer.send(heartbeat);
      heartbeat_sent = true;
    }
    if (!commanded && t >= 1.1) {
      peer.send(px4::setOffboardModeCommand(1));
      peer.send(px4::armDisarmCommand(1, true));
      peer.send(statustext(px4::kSeverityInfo, "coni: tracking"));
      commanded = true;
    }
    peer.receive(0.001, t0);
  }
  runner.join();

  // Rates over [0.5, 3.5) s of wall clock: a tenth of slack for a shared machine's scheduling.
  EXPECT_NEAR(peer.rate_hz(1, mavlink::HighresImu::kId, 0.5, 3.5), 50.0, 5.0);
  EXPECT_NEAR(peer.rate_hz(1, mavlink::AttitudeQuaternion::kId, 0.5, 3.5), 50.0, 5.0);
  EXPECT_NEAR(peer.rate_hz(1, mavlink::Odometry::kId, 0.5, 3.5), 30.0, 3.0);
  EXPECT_NEAR(peer.rate_hz(2, mavlink::HighresImu::kId, 0.5, 3.5), 200.0, 20.0);
  EXPECT_NEAR(peer.rate_hz(3, mavlink::Odometry::kId, 0.5, 3.5), 100.0, 10.0);
  EXPECT_NEAR(peer.rate_hz(1, mavlink::Heartbeat::kId, 0.0, 5.0), 1.0, 0.21);  // 5 or 6 in 5 s
  // The target at rest (still motion): FRD z reads -g (the paper's 0.025 m/s^2 noise: 8 sigma).
  ASSERT_GT(peer.target_imu.size(), 500u);
  for (std::size_t i = 0; i < peer.target_imu.size(); ++i) {
    EXPECT_NEAR(peer.target_imu[i].zacc_mps2, -kGravity_mps2, 0.2);
    if (i > 0) {
      EXPECT_GT(peer.target_imu[i].time_usec, peer.target_imu[i - 1].time_usec);
    }
  }
  for (const mavlink::Odometry& o : peer.relative) EXPECT_EQ(o.frame_id, px4::kFrameBodyFrd);
  for (const mavlink::Odometry& o : peer.local) EXPECT_EQ(o.frame_id, px4::kFrameLocalNed);
  // The relative ODOMETRY's UNIX stamps: within a second of this machine's clock.
  ASSERT_FALSE(peer.relative.empty());
  EXPECT_NEAR(static_cast<double>(peer.relative.back().time_usec) * 1e-6, unixNow_s(), 1.0);
  // The commands ACKed: the mode change twice, the arming once, all accepted.
  ASSERT_EQ(peer.acks.size(), 3u);
  for (const auto& ack : peer.acks) EXPECT_EQ(ack.result, static_cast<std::uint8_t>(px4::CommandResult::kAccepted));
  // The flight: about 2.5 s on hover and zero rates; e_true counted from "coni: tracking".
  ASSERT_TRUE(simulation.trackingStart_s().has_value());
  EXPECT_GT(simulation.trueErrorSteps(), 300);
  EXPECT_LT(simulation.maxTrueError_m(), 0.02);
  // Silence from 3.6 s: the failsafe one second after the last setpoint's arrival, within one
  // world step, as the autopilot's clock (the simulation's) sees it.
  ASSERT_EQ(simulation.autopilot().failsafes().size(), 1u);
  const FailsafeEvent& failsafe = simulation.autopilot().failsafes()[0];
  EXPECT_GT(failsafe.since_setpoint_s, 1.0);
  EXPECT_LE(failsafe.since_setpoint_s, 1.0 + simulation.step_s() + 1e-9);
  EXPECT_NEAR(failsafe.t_s, 4.6, 0.1);
  // TIMESYNC: its requests at 10 Hz, and our answers' round trips measured on loopback.
  EXPECT_NEAR(static_cast<double>(peer.timesync_requests.size()), 50.0, 6.0);
  ASSERT_GT(simulation.timesyncRoundTrips_s().size(), 30u);
  for (double rtt : simulation.timesyncRoundTrips_s()) EXPECT_LT(rtt, 0.1);
  // Our HEARTBEAT forwarded back under our own ids, as PX4 routes it.
  EXPECT_EQ((peer.from_other_components[{1, kConiComponent}]), 1);
  EXPECT_EQ(simulation.sent().forwarded_heartbeats, 1u);
  EXPECT_EQ(stats.send_failures, 0u);
  EXPECT_GE(stats.loop_turns, 1000u);
}

TEST(VehicleSimLink, InjectsGarbageBrokenChecksumsForeignSystemsStaleStampsAndAFlood) {
  Peer peer;
  VehicleSimulation simulation(sim::loadSimulatorConfig("paper", "", {}), AutopilotConfig{}, VehicleSimOptions{});
  link::Link link(link::parseLinkUrl(peer.url()));
  RunOptions options;
  options.duration_s = 1.0;
  for (InjectionKind kind : kInjectionKinds) options.injections.push_back({kind, kind == InjectionKind::kFlood ? 1000.0 : 20.0});
  RunStats stats;
  const double t0 = link::monotonicNow_s();
  std::thread runner([&] { stats = run(simulation, link, options, nullptr); });
  while (link::monotonicNow_s() - t0 < options.duration_s + 0.2) peer.receive(0.005, t0);
  runner.join();
  // Each kind at its rate over 1 s (the first at 1 / rate), the count the runner decides; a
  // runner that fell behind the clock (a loaded machine) ends with up to rate x its lateness
  // still due.
  for (std::size_t k = 0; k < std::size(kInjectionKinds); ++k) {
    const double rate_hz = kInjectionKinds[k] == InjectionKind::kFlood ? 1000.0 : 20.0;
    EXPECT_NEAR(static_cast<double>(stats.injected[k]), rate_hz, 2.0 + rate_hz * stats.max_behind_s)
        << injectionKindName(kInjectionKinds[k]);
  }
  const mavlink::ParserStats& p = peer.parser.stats();
  EXPECT_GE(p.bad_checksum, stats.injected[1]);  // every broken frame refused (garbage may add more)
  EXPECT_GT(p.garbage_bytes, 0u);
  EXPECT_NEAR(static_cast<double>(peer.arrivals[{kForeignSystem, mavlink::Odometry::kId}].size()),
              static_cast<double>(stats.injected[2]), 0.5);
  EXPECT_NEAR(static_cast<double>(peer.arrivals[{kForeignSystem, mavlink::AttitudeQuaternion::kId}].size()),
              static_cast<double>(stats.injected[4]), 0.5);
  // The stale ODOMETRY from system 3: stamped 2 s before the newest, between the true ones.
  int stale = 0;
  std::uint64_t newest = 0;
  for (const mavlink::Odometry& o : peer.relative) {
    if (newest > o.time_usec + 1'500'000) ++stale;
    newest = std::max(newest, o.time_usec);
  }
  EXPECT_NEAR(stale, static_cast<double>(stats.injected[3]), 0.5);
}

}  // namespace
}  // namespace coni::vehicle_sim
