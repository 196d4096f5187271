// The vehicle simulator without IO: the PX4 subset's rules (autopilot.hpp) and the streams,
// the hold and a short closed loop of VehicleSimulation (vehicle_simulation.hpp), in simulated
// time. The wall-clock run over a socket is in test_vehicle_sim_link.cpp.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <gtest/gtest.h>

#include "coni/common/physics.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/px4/wire_frames.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/trajectories/spec.hpp"
#include "coni/vehicle_sim/autopilot.hpp"
#include "coni/vehicle_sim/vehicle_simulation.hpp"

namespace coni::vehicle_sim {
namespace {

constexpr std::uint8_t kConi = 1, kConiComponent = px4::kOnboardComputerComponent;

mavlink::SetAttitudeTarget hoverSetpoint(double hover_throttle = 0.4926) {
  mpc::Command hover;
  return px4::setpointFromCommand(hover, hover_throttle, 0, 1, 1);
}

std::vector<mavlink::CommandAck> acksOf(const std::vector<AutopilotMessage>& messages) {
  std::vector<mavlink::CommandAck> acks;
  for (const AutopilotMessage& m : messages)
    if (const auto* ack = std::get_if<mavlink::CommandAck>(&m)) acks.push_back(*ack);
  return acks;
}

std::vector<std::string> textsOf(const std::vector<AutopilotMessage>& messages) {
  std::vector<std::string> texts;
  for (const AutopilotMessage& m : messages)
    if (const auto* text = std::get_if<mavlink::Statustext>(&m)) texts.push_back(statustextText(*text));
  return texts;
}

// Streams setpoints every 10 ms over [from_s, to_s), ticking as it goes.
void streamSetpoints(Autopilot& autopilot, double from_s, double to_s) {
  for (double t = from_s; t < to_s - 1e-9; t += 0.01) {
    autopilot.setpoint(hoverSetpoint(), t);
    autopilot.tick(t);
  }
}

// An autopilot past the boot refusal, streaming, switched to OFFBOARD and armed at t = 3.
Autopilot armedInOffboard() {
  Autopilot autopilot(AutopilotConfig{});
  streamSetpoints(autopilot, 1.5, 3.0);
  autopilot.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 3.0);
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 3.0);
  autopilot.takeMessages();
  return autopilot;
}

TEST(Autopilot, BootsDisarmedInPositionAndItsHeartbeatSaysSo) {
  Autopilot autopilot(AutopilotConfig{});
  autopilot.tick(0.0);
  const auto messages = autopilot.takeMessages();
  ASSERT_EQ(messages.size(), 1u);
  const auto& h = std::get<mavlink::Heartbeat>(messages[0]);
  EXPECT_EQ(h.type, px4::kTypeQuadrotor);
  EXPECT_EQ(h.autopilot, px4::kAutopilotPx4);
  EXPECT_FALSE(px4::isArmed(h));
  EXPECT_FALSE(px4::isOffboard(h));
  EXPECT_EQ(px4::modeName(h.custom_mode), "position");
  EXPECT_EQ(h.base_mode & px4::kModeFlagCustomModeEnabled, px4::kModeFlagCustomModeEnabled);
}

TEST(Autopilot, RefusesArmingForTwoSecondsAfterBootWithPx4sPreflightText) {
  Autopilot autopilot(AutopilotConfig{});
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 1.9);
  auto messages = autopilot.takeMessages();
  ASSERT_EQ(acksOf(messages).size(), 1u);
  EXPECT_EQ(acksOf(messages)[0].result, static_cast<std::uint8_t>(px4::CommandResult::kTemporarilyRejected));
  EXPECT_EQ(acksOf(messages)[0].target_system, kConi);
  EXPECT_EQ(acksOf(messages)[0].target_component, kConiComponent);
  EXPECT_EQ(textsOf(messages), std::vector<std::string>{"Preflight Fail: heading estimate not stable"});
  EXPECT_FALSE(autopilot.armed());
  // After it (in POSITION: no setpoint stream needed), the same command is accepted.
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 2.0);
  EXPECT_EQ(acksOf(autopilot.takeMessages())[0].result, static_cast<std::uint8_t>(px4::CommandResult::kAccepted));
  EXPECT_TRUE(autopilot.armed());
}

TEST(Autopilot, AcksAModeChangeTwiceByDefaultAndOnceWhenTold) {
  Autopilot twice(AutopilotConfig{});
  twice.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 0.5);
  const auto acks = acksOf(twice.takeMessages());
  ASSERT_EQ(acks.size(), 2u);
  for (const auto& ack : acks) {
    EXPECT_EQ(ack.command, px4::kCommandDoSetMode);
    EXPECT_EQ(ack.result, static_cast<std::uint8_t>(px4::CommandResult::kAccepted));
  }
  EXPECT_TRUE(twice.offboard());
  // The mode switch is accepted without setpoints; the same mode again is ACKed once.
  twice.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 0.6);
  EXPECT_EQ(acksOf(twice.takeMessages()).size(), 1u);
  AutopilotConfig config;
  config.ack_mode_change_twice = false;
  Autopilot once(config);
  once.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 0.5);
  EXPECT_EQ(acksOf(once.takeMessages()).size(), 1u);
}

TEST(Autopilot, RefusesArmingInOffboardUntilSetpointsStreamedForOneSecond) {
  Autopilot autopilot(AutopilotConfig{});
  streamSetpoints(autopilot, 2.5, 3.0);  // 0.5 s of stream
  autopilot.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 3.0);
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 3.0);
  auto acks = acksOf(autopilot.takeMessages());
  ASSERT_EQ(acks.size(), 3u);
  EXPECT_EQ(acks[2].result, static_cast<std::uint8_t>(px4::CommandResult::kDenied));
  EXPECT_FALSE(autopilot.armed());
  streamSetpoints(autopilot, 3.0, 3.51);  // now 1.0 s
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 3.51);
  acks = acksOf(autopilot.takeMessages());
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].result, static_cast<std::uint8_t>(px4::CommandResult::kAccepted));
  EXPECT_TRUE(autopilot.obeysSetpoints());
}

TEST(Autopilot, ObeysSetpointsOnlyArmedInOffboard) {
  Autopilot autopilot(AutopilotConfig{});
  streamSetpoints(autopilot, 2.0, 3.2);
  EXPECT_FALSE(autopilot.obeysSetpoints());  // disarmed in POSITION
  autopilot.command(px4::armDisarmCommand(1, true), kConi, kConiComponent, 3.2);
  EXPECT_TRUE(autopilot.armed());
  EXPECT_FALSE(autopilot.obeysSetpoints());  // armed in POSITION
  autopilot.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, 3.2);
  EXPECT_TRUE(autopilot.obeysSetpoints());
  const std::uint64_t obeyed = autopilot.setpointsObeyed();
  streamSetpoints(autopilot, 3.21, 3.3);
  EXPECT_EQ(autopilot.setpointsObeyed(), obeyed + 9);
}

TEST(Autopilot, LeavesOffboardIntoItsHoldOneSecondAfterTheLastSetpointWithinOneTick) {
  Autopilot autopilot = armedInOffboard();
  streamSetpoints(autopilot, 3.0, 5.0);  // the last at 4.99
  const double tick = 0.01;
  double t = 4.99;
  while (autopilot.offboard() && t < 10.0) autopilot.tick(t += tick);
  ASSERT_EQ(autopilot.failsafes().size(), 1u);
  const FailsafeEvent& event = autopilot.failsafes()[0];
  EXPECT_GT(event.since_setpoint_s, 1.0);
  EXPECT_LE(event.since_setpoint_s, 1.0 + tick + 1e-9);
  EXPECT_TRUE(event.armed);
  EXPECT_TRUE(autopilot.inFailsafe());
  EXPECT_TRUE(autopilot.armed());
  EXPECT_EQ(px4::modeName(autopilot.customMode()), "auto.loiter");
  const auto texts = textsOf(autopilot.takeMessages());
  EXPECT_NE(std::find(texts.begin(), texts.end(), "Failsafe activated: no offboard signal, holding"), texts.end());
  EXPECT_EQ(autopilot.modeHistory().back().cause, "failsafe");
  // Setpoints again do not take it back: it stays in its hold until told.
  streamSetpoints(autopilot, t, t + 0.5);
  EXPECT_FALSE(autopilot.obeysSetpoints());
}

TEST(Autopilot, RefusesDisarmingUntilItsLandDetectorAgreesOrTheCommandForces) {
  Autopilot autopilot = armedInOffboard();
  autopilot.command(px4::armDisarmCommand(1, false), kConi, kConiComponent, 4.0);
  auto acks = acksOf(autopilot.takeMessages());
  EXPECT_EQ(acks[0].result, static_cast<std::uint8_t>(px4::CommandResult::kDenied));
  // On the deck at a fifth of hover thrust: landed after 3 s, not before.
  for (double t = 4.0; t <= 6.9; t += 0.01) autopilot.landDetector(true, 0.2, t);
  EXPECT_FALSE(autopilot.landed());
  for (double t = 6.9; t <= 7.05; t += 0.01) autopilot.landDetector(true, 0.2, t);
  EXPECT_TRUE(autopilot.landed());
  autopilot.command(px4::armDisarmCommand(1, false), kConi, kConiComponent, 7.1);
  acks = acksOf(autopilot.takeMessages());
  EXPECT_EQ(acks[0].result, static_cast<std::uint8_t>(px4::CommandResult::kAccepted));
  EXPECT_FALSE(autopilot.armed());
  // In the air the force magic disarms at once.
  Autopilot forced = armedInOffboard();
  mavlink::CommandLong disarm = px4::armDisarmCommand(1, false);
  disarm.param2 = px4::kForceMagic;
  forced.command(disarm, kConi, kConiComponent, 4.0);
  EXPECT_FALSE(forced.armed());
}

TEST(Autopilot, ItsOneHertzHeartbeatShowsAModeChangeUpToASecondLate) {
  Autopilot autopilot(AutopilotConfig{});
  std::vector<std::pair<double, mavlink::Heartbeat>> beats;
  for (int i = 0; i < 300; ++i) {
    const double t = 0.01 * i;
    if (i == 30) autopilot.command(px4::setOffboardModeCommand(1), kConi, kConiComponent, t);
    autopilot.tick(t);
    for (const AutopilotMessage& m : autopilot.takeMessages())
      if (const auto* h = std::get_if<mavlink::Heartbeat>(&m)) beats.push_back({t, *h});
  }
  ASSERT_EQ(beats.size(), 3u);  // at 0, 1, 2 s
  EXPECT_NEAR(beats[1].first, 1.0, 0.011);
  EXPECT_FALSE(px4::isOffboard(beats[0].second));
  EXPECT_TRUE(px4::isOffboard(beats[1].second));  // 0.7 s after the change
}

TEST(Autopilot, ReportsTheMissionComputerLostFiveSecondsAfterItsLastHeartbeat) {
  Autopilot autopilot(AutopilotConfig{});
  autopilot.tick(0.0);
  autopilot.takeMessages();
  autopilot.missionComputerHeartbeat(1.0);
  for (double t = 1.0; t <= 5.99; t += 0.01) autopilot.tick(t);
  EXPECT_TRUE(textsOf(autopilot.takeMessages()).empty());
  autopilot.tick(6.01);
  EXPECT_EQ(textsOf(autopilot.takeMessages()), std::vector<std::string>{"Onboard computer lost"});
}

TEST(Autopilot, RecordsACommandForAnotherSystemWithoutAckingIt) {
  Autopilot autopilot(AutopilotConfig{});
  autopilot.command(px4::armDisarmCommand(7, true), kConi, kConiComponent, 3.0);
  EXPECT_TRUE(acksOf(autopilot.takeMessages()).empty());
  ASSERT_EQ(autopilot.commands().size(), 1u);
  EXPECT_FALSE(autopilot.commands()[0].addressed);
  EXPECT_FALSE(autopilot.armed());
}

TEST(Autopilot, APilotSwitchesToOffboardAndArmsOnceSetpointsStream) {
  AutopilotConfig config;
  config.pilot_offboard_at_s = 2.5;
  Autopilot autopilot(config);
  for (double t = 0.0; t < 2.9; t += 0.01) autopilot.tick(t);
  EXPECT_FALSE(autopilot.armed());  // no setpoints yet: the pilot's arming is refused, retried
  EXPECT_TRUE(autopilot.offboard() || autopilot.modeHistory().back().cause == "offboard-lost");
  streamSetpoints(autopilot, 2.9, 4.6);
  EXPECT_TRUE(autopilot.obeysSetpoints());
  EXPECT_EQ(autopilot.modeHistory().back().cause, "pilot");
  EXPECT_TRUE(autopilot.commands().empty());
}

// ---- VehicleSimulation, in simulated time ----

sim::SimulatorConfig profile(const std::string& name, const std::string& motion = "still") {
  std::vector<ConfigOverride> set = {{"motion.type", motion}};
  return sim::loadSimulatorConfig(name, "", set);
}

struct Collected {
  std::map<std::pair<int, std::uint32_t>, int> counts;  // (system, message id)
  std::vector<std::pair<double, mavlink::HighresImu>> target_imu, autopilot_imu;
  std::vector<std::pair<double, mavlink::Odometry>> odometry;
};

// Advances step by step to t_s, decoding what it sends through the codec (as a peer would).
void run(VehicleSimulation& simulation, double t_s, Collected& out) {
  while (simulation.time_s() + simulation.step_s() <= t_s + 1e-9) {
    simulation.advanceTo(simulation.time_s() + simulation.step_s());
    for (const Outgoing& o : simulation.takeOutgoing()) {
      std::visit(
          [&](const auto& message) {
            std::uint8_t bytes[mavlink::kMaxFrameBytes];
            const std::size_t size = mavlink::encode(message, {0, o.system_id, o.component_id}, bytes);
            ASSERT_GT(size, 0u);
            mavlink::Parser parser;
            parser.feed(std::span<const std::uint8_t>(bytes, size), [&](const mavlink::Frame& frame) {
              ++out.counts[{frame.header.system_id, frame.header.message_id}];
              mavlink::HighresImu imu;
              mavlink::Odometry odometry;
              if (mavlink::decode(frame, imu)) {
                (frame.header.system_id == kTargetSystem ? out.target_imu : out.autopilot_imu).push_back({simulation.time_s(), imu});
              } else if (mavlink::decode(frame, odometry) && frame.header.system_id == kLocalisationSystem) {
                out.odometry.push_back({simulation.time_s(), odometry});
              }
            });
          },
          o.message);
    }
  }
}

TEST(VehicleSimulation, HoldsTheQuadrotorAtTheStartOverACirclingTargetUntilSetpointsAreObeyed) {
  VehicleSimOptions options;
  options.start_N_m = {-1.0, 0.5, 2.0};
  VehicleSimulation simulation(profile("paper", "circle"), AutopilotConfig{}, options);
  Collected collected;
  for (double t = 0.5; t <= 3.0; t += 0.5) {
    run(simulation, t, collected);
    const mpc::RelativeState truth = simulation.simulator().trueRelativeState();
    EXPECT_LT((truth.p_N_m - options.start_N_m).norm(), 1e-9) << "at " << t;
    EXPECT_LT(truth.v_N_mps.norm(), 1e-9);
  }
  EXPECT_TRUE(simulation.held());
  EXPECT_GT(simulation.simulator().target().velocity_W_mps.norm(), 0.5);  // the target drives on
}

TEST(VehicleSimulation, StreamsTheThreeSystemsAtTheirRates) {
  VehicleSimulation simulation(profile("paper"), AutopilotConfig{}, VehicleSimOptions{});
  Collected collected;
  run(simulation, 2.0, collected);
  const auto count = [&](int system, std::uint32_t id) { return collected.counts[{system, id}]; };
  // 2 s: HEARTBEAT at 0, 1, 2 s; 50 Hz IMU and attitude; 30 Hz local ODOMETRY; 10 Hz TIMESYNC;
  // the target's IMU at the paper's 200 Hz; the paper's estimate at 100 Hz.
  EXPECT_EQ(count(1, mavlink::Heartbeat::kId), 3);
  EXPECT_EQ(count(1, mavlink::HighresImu::kId), 100);
  EXPECT_EQ(count(1, mavlink::AttitudeQuaternion::kId), 100);
  EXPECT_NEAR(count(1, mavlink::Odometry::kId), 60, 1);
  EXPECT_EQ(count(1, mavlink::Timesync::kId), 20);
  EXPECT_EQ(count(2, mavlink::HighresImu::kId), 400);
  EXPECT_EQ(count(3, mavlink::Odometry::kId), 200);
  EXPECT_EQ(collected.counts.size(), 7u);  // nothing else
}

TEST(VehicleSimulation, ATargetAtRestReadsMinusGOnItsFrdZAndItsStampsIncrease) {
  VehicleSimOptions options;
  options.target_boot_age_s = 500.0;
  VehicleSimulation simulation(profile("ideal"), AutopilotConfig{}, options);
  Collected collected;
  run(simulation, 1.0, collected);
  ASSERT_EQ(collected.target_imu.size(), 200u);
  std::uint64_t last = 0;
  for (const auto& [t, imu] : collected.target_imu) {
    EXPECT_NEAR(imu.zacc_mps2, -kGravity_mps2, 1e-5);  // ideal: no noise
    EXPECT_NEAR(imu.xacc_mps2, 0.0, 1e-6);
    EXPECT_NEAR(imu.yacc_mps2, 0.0, 1e-6);
    EXPECT_GT(imu.time_usec, last);
    last = imu.time_usec;
    // Its own boot time: 500 s at the simulation's start; sent when taken (no latency in ideal).
    EXPECT_NEAR(static_cast<double>(imu.time_usec) * 1e-6, 500.0 + t, 1e-6);
  }
  // The held quadrotor at rest over a still target reads the same.
  for (const auto& [t, imu] : collected.autopilot_imu) EXPECT_NEAR(imu.zacc_mps2, -kGravity_mps2, 1e-6) << t;
}

TEST(VehicleSimulation, SendsEachRelativeMeasurementWhenItArrivesStampedWhenTakenAndDropsSome) {
  // The realistic localisation: 50 Hz, 30 ms latency, 2 % dropouts.
  VehicleSimOptions options;
  options.unix_at_start_s = 1.7e9;
  VehicleSimulation simulation(profile("realistic"), AutopilotConfig{}, options);
  Collected collected;
  run(simulation, 20.0, collected);
  const std::size_t n = collected.odometry.size();
  EXPECT_LT(n, 1000u);  // 1000 taken in (0, 20 s], less those in flight at the end and the dropped
  EXPECT_GT(n, 1000u - 50u);  // 2 % of 1000 is 20 +- 4.4 (binomial sd): 50 is beyond 6 sd
  std::uint64_t last = 0;
  for (const auto& [t, odometry] : collected.odometry) {
    EXPECT_EQ(odometry.frame_id, px4::kFrameBodyFrd);
    const double stamp = static_cast<double>(odometry.time_usec) * 1e-6 - 1.7e9;
    EXPECT_NEAR(t - stamp, 0.03, 1e-6);  // the latency; UNIX stamps resolve 0.24 us as doubles
    EXPECT_GT(odometry.time_usec, last);
    last = odometry.time_usec;
  }
  EXPECT_EQ(simulation.sent().odometry, n);
}

TEST(VehicleSimulation, TheTestHooksStopTheOdometryAndTheTargetImu) {
  VehicleSimOptions options;
  options.stop_odometry_at_s = 0.5;
  options.stop_target_imu_at_s = 0.25;
  VehicleSimulation simulation(profile("paper"), AutopilotConfig{}, options);
  Collected collected;
  run(simulation, 1.0, collected);
  EXPECT_EQ(collected.odometry.size(), 49u);      // 10 ms .. 490 ms
  EXPECT_EQ(collected.target_imu.size(), 49u);    // 5 ms .. 245 ms
  for (const auto& [t, odometry] : collected.odometry) EXPECT_LT(t, 0.5);
  for (const auto& [t, imu] : collected.target_imu) EXPECT_LT(t, 0.25);
}

// Frames as coni sends them (system 1, component 191).
mavlink::Frame frameOf(const auto& message) {
  std::uint8_t bytes[mavlink::kMaxFrameBytes];
  const std::size_t size = mavlink::encode(message, {0, kConi, kConiComponent}, bytes);
  mavlink::Frame out;
  mavlink::Parser parser;
  parser.feed(std::span<const std::uint8_t>(bytes, size), [&](const mavlink::Frame& frame) { out = frame; });
  return out;
}

TEST(VehicleSimulation, FliesATrivialOffboardControllerAndHoldsAfterItsFailsafe) {
  // The test plays the controller: hover thrust, zero rates, from 1 s; OFFBOARD and arming at
  // 2.5 s (past the boot refusal and a second of stream); it stops at 5 s.
  sim::SimulatorConfig config = profile("paper");
  VehicleSimOptions options;
  options.start_N_m = {-1.0, 0.0, 2.0};
  const mpc::FixedPointWindow point(options.start_N_m);
  options.reference = &point;
  VehicleSimulation simulation(config, AutopilotConfig{}, options);
  const mavlink::SetAttitudeTarget hover = hoverSetpoint(config.vehicle.hover_throttle);
  for (double t = 0.0; t < 5.0 - 1e-9; t += 0.01) {
    simulation.advanceTo(t);
    if (t >= 1.0) simulation.receive(frameOf(hover), t);
    if (std::abs(t - 2.5) < 1e-6) {
      simulation.receive(frameOf(px4::setOffboardModeCommand(1)), t);
      simulation.receive(frameOf(px4::armDisarmCommand(1, true)), t);
      simulation.receive(frameOf(statustext(px4::kSeverityInfo, "coni: tracking")), t);
    }
    simulation.takeOutgoing();
  }
  EXPECT_TRUE(simulation.autopilot().obeysSetpoints());
  EXPECT_FALSE(simulation.held());
  // 2.5 s on hover thrust with zero rates from rest, level: it stays within millimetres
  // (the paper's rate loop and rotors, no wind, no mismatch: nothing pushes it).
  const mpc::RelativeState flown = simulation.simulator().trueRelativeState();
  EXPECT_LT((flown.p_N_m - options.start_N_m).norm(), 0.01);
  ASSERT_TRUE(simulation.trackingStart_s().has_value());
  EXPECT_LT(simulation.maxTrueError_m(), 0.01);
  EXPECT_NEAR(simulation.trueErrorSteps(), 250, 1);
  // Silence: the failsafe within 1 s plus one step; then the hold keeps it within 0.1 m.
  simulation.advanceTo(8.0);
  ASSERT_EQ(simulation.autopilot().failsafes().size(), 1u);
  const FailsafeEvent& event = simulation.autopilot().failsafes()[0];
  EXPECT_LE(event.since_setpoint_s, 1.0 + simulation.step_s() + 1e-9);
  EXPECT_GT(event.since_setpoint_s, 1.0);
  EXPECT_LT((simulation.simulator().trueRelativeState().p_N_m - options.start_N_m).norm(), 0.1);
}

TEST(VehicleSimulation, ALandedVehicleIsDisarmedOnlyAfterThreeSecondsOnTheDeckAtLowThrust) {
  // Armed in OFFBOARD 5 cm above the pad (the paper's skid point 2 cm below the body), sinking
  // on a little less than hover, then at the controller's minimum thrust on the deck.
  VehicleSimOptions options;
  options.start_N_m = {0.0, 0.0, 0.05};
  const mpc::FixedPointWindow pad(Eigen::Vector3d::Zero());
  options.reference = &pad;
  const sim::SimulatorConfig config = profile("paper");
  VehicleSimulation simulation(config, AutopilotConfig{}, options);
  mpc::Command sink;
  sink.thrust_mps2 = 9.0;
  mpc::Command idle;
  idle.thrust_mps2 = 2.0;
  std::optional<double> disarmed_at;
  for (long k = 0; k < 1000 && !disarmed_at; ++k) {
    const double t = 0.01 * k;
    simulation.advanceTo(t);
    const bool down = simulation.touchdown().reached;
    simulation.receive(frameOf(px4::setpointFromCommand(down ? idle : sink, config.vehicle.hover_throttle, 0, 1, 1)), t);
    if (k == 250) {
      simulation.receive(frameOf(px4::setOffboardModeCommand(1)), t);
      simulation.receive(frameOf(px4::armDisarmCommand(1, true)), t);
      simulation.receive(frameOf(statustext(px4::kSeverityInfo, "coni: tracking")), t);
    }
    if (down && k % 10 == 0) {  // a runtime asking to disarm every 100 ms once down
      simulation.receive(frameOf(px4::armDisarmCommand(1, false)), t);
      if (!simulation.autopilot().armed()) disarmed_at = t;
    }
  }
  ASSERT_TRUE(simulation.touchdown().reached);
  EXPECT_TRUE(simulation.touchdown().on_pad && simulation.touchdown().soft);
  ASSERT_TRUE(disarmed_at.has_value());
  // 3 s of the land detector from the first low-thrust step on the deck, to the next request.
  EXPECT_NEAR(*disarmed_at - simulation.touchdown().t_s, 3.0, 0.12);
  int refused = 0;
  for (const ReceivedCommand& c : simulation.autopilot().commands())
    refused += c.command.command == px4::kCommandComponentArmDisarm && c.command.param1 == 0.0f &&
               c.result == static_cast<std::uint8_t>(px4::CommandResult::kDenied);
  EXPECT_GE(refused, 28);
  // Disarmed on the deck it stays there, moving with it.
  const Eigen::Vector3d landed = simulation.simulator().trueRelativeState().p_N_m;
  simulation.advanceTo(simulation.time_s() + 1.0);
  EXPECT_LT((simulation.simulator().trueRelativeState().p_N_m - landed).norm(), 1e-9);
  EXPECT_TRUE(simulation.grounded());
}

TEST(VehicleSimulation, TheHoldBringsADisplacedVehicleBackAndLevel) {
  sim::QuadrotorState quad;
  quad.position_W_m = {1.0, 0.0, 2.0};
  const mpc::Command c = VehicleSimulation::holdCommand(quad, Eigen::Vector3d(0.0, 0.0, 2.0), 0.0, 19.9);
  // 1 m to the east: it pitches towards -x (a negative rate about y_B) and holds its weight.
  EXPECT_LT(c.rate_B_radps.y(), 0.0);
  EXPECT_NEAR(c.thrust_mps2, kGravity_mps2, 1e-9);  // level now: the thrust along z_B is the weight
  const mpc::Command at = VehicleSimulation::holdCommand(quad, quad.position_W_m, 0.0, 19.9);
  EXPECT_LT(at.rate_B_radps.norm(), 1e-12);
}

}  // namespace
}  // namespace coni::vehicle_sim

namespace coni::vehicle_sim {
namespace {

// The onboard controller of `coni fly` on what the vehicle simulator sends, decoded from its
// frames and converted back by coni::px4 (the stamps mapped to the controller's clock, 0 at
// "coni: tracking", as a runtime's clocks would), its commands sent as setpoints: the world
// against coni fly's.
struct ThroughTheVehicleSim {
  double mean_true_error_m;
  TouchdownReport touchdown;
};
ThroughTheVehicleSim flyThroughTheVehicleSim(const sim::SimulatorConfig& config, const mpc::ReferenceWindow& window, double track_s,
                                             bool landing = false) {
  VehicleSimOptions options;
  options.start_N_m = window.at(0.0, false).p_N_m;
  options.reference = &window;
  options.flight_duration_s = track_s;
  options.landing = landing;
  options.keep_truth = false;
  VehicleSimulation simulation(config, AutopilotConfig{}, options);
  const onboard::OnboardConfig onboard_config = onboard::controllerPreset("default");
  onboard::OnboardController controller(onboard_config, onboard::modelledVehicle(onboard_config, config.vehicle), 0.0);
  sim::MovingAverage accel(config.imu.filter_window), gyro(config.imu.filter_window);
  mpc::RelativeState newest = simulation.simulator().trueRelativeState();
  mpc::FrameMotion filtered;
  const double tracking_at = 2.0;  // past the autopilot's 2 s boot refusal, setpoints streaming from 0.5 s
  mpc::Command command;
  for (long k = 0; k * 0.01 < tracking_at + track_s + 0.005 && !(landing && simulation.touchdown().reached); ++k) {
    const double t = 0.01 * k;
    simulation.advanceTo(t);
    for (const Outgoing& o : simulation.takeOutgoing()) {
      std::uint8_t bytes[mavlink::kMaxFrameBytes];
      const std::size_t size =
          std::visit([&](const auto& m) { return mavlink::encode(m, {0, o.system_id, o.component_id}, bytes); }, o.message);
      mavlink::Parser parser;
      parser.feed(std::span<const std::uint8_t>(bytes, size), [&](const mavlink::Frame& frame) {
        mavlink::HighresImu imu;
        mavlink::Odometry odometry;
        if (frame.header.system_id == kTargetSystem && mavlink::decode(frame, imu)) {
          mpc::FrameMotion raw;
          ASSERT_EQ(px4::frameMotionFromHighresImu(imu, raw), px4::ImuCheck::kOk);
          controller.addImu(static_cast<double>(imu.time_usec) * 1e-6 - options.target_boot_age_s - tracking_at, t - tracking_at, raw);
          filtered.specific_force_N_mps2 = accel.push(raw.specific_force_N_mps2);
          filtered.rate_N_radps = gyro.push(raw.rate_N_radps);
        } else if (frame.header.system_id == kLocalisationSystem && mavlink::decode(frame, odometry)) {
          mpc::RelativeState state;
          ASSERT_EQ(px4::relativeStateFromOdometry(odometry, state), px4::OdometryCheck::kOk);
          controller.addMeasurement(static_cast<double>(odometry.time_usec) * 1e-6 - options.unix_at_start_s - tracking_at,
                                    t - tracking_at, state);
          newest = state;
        }
      });
    }
    if (t >= tracking_at - 1e-9) {
      onboard::OnboardStepInfo info;
      command = controller.step(t - tracking_at, newest, filtered, window, info);
    }
    if (t >= 0.5 - 1e-9) simulation.receive(frameOf(px4::setpointFromCommand(command, config.vehicle.hover_throttle, 0, 1, 1)), t);
    if (std::abs(t - tracking_at) < 1e-9) {
      simulation.receive(frameOf(px4::setOffboardModeCommand(1)), t);
      simulation.receive(frameOf(px4::armDisarmCommand(1, true)), t);
      simulation.receive(frameOf(statustext(px4::kSeverityInfo, "coni: tracking")), t);
    }
  }
  EXPECT_TRUE(simulation.autopilot().obeysSetpoints());
  if (!landing) {
    EXPECT_NEAR(simulation.trueErrorSteps(), std::lround(track_s / 0.01), 1);
  }
  return {simulation.meanTrueError_m(), simulation.touchdown()};
}

TEST(VehicleSimulation, TheOnboardControllerOnItsMessagesTracksACirclingTargetAsCloselyAsInFly) {
  const Eigen::Vector3d point(-1.0, 0.0, 2.0);
  const double track_s = 8.0;
  for (const char* name : {"paper", "realistic"}) {
    sim::SimulatorConfig config = profile(name, "circle");
    const double through = flyThroughTheVehicleSim(config, mpc::FixedPointWindow(point), track_s).mean_true_error_m;
    sim::FlightOptions flight;
    flight.duration_s = track_s;
    flight.keep_log = false;
    const sim::FlightResult fly = sim::fly(config, onboard::controllerPreset("default"), mpc::FixedPointWindow(point), flight);
    const double in_fly = fly.metrics.mean_true_error_m;
    // The same world, controller and reference; what differs: the noise draws (the streams
    // start 2 s before tracking here), the 1 ms step a setpoint waits for, the wire's float32,
    // and the start (held in place here, on the reference's first state in fly) and in the
    // realistic profile the command delay the link replaces (none here, 6.6 ms in fly).
    std::printf("%s: e_true %.4f m through the vehicle simulator, %.4f m in fly\n", name, through, in_fly);
    EXPECT_NEAR(through, in_fly, 0.5 * in_fly + 0.005) << name;
  }
}

TEST(VehicleSimulation, TheOnboardControllerOnItsMessagesLandsOnACirclingTargetAsInFly) {
  const auto authored =
      trajectories::author(trajectories::loadSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/landing.yaml", {}), "landing");
  const sim::FlightRules rules = sim::fixedPlanRules(authored.reference);
  ASSERT_TRUE(rules.stop_at_touchdown);
  const mpc::FixedPlanWindow window(authored.reference);
  for (const char* name : {"paper", "realistic"}) {
    sim::SimulatorConfig config = profile(name, "circle");
    const ThroughTheVehicleSim through = flyThroughTheVehicleSim(config, window, rules.duration_s, true);
    sim::FlightOptions flight;
    flight.duration_s = rules.duration_s;
    flight.stop_at_touchdown = true;
    flight.keep_log = false;
    const sim::FlightResult fly = sim::fly(config, onboard::controllerPreset("default"), window, flight);
    const sim::Touchdown& in_fly = fly.metrics.touchdown;
    std::printf("%s: touchdown at %.2f s, %.4f m from the centre at %.3f m/s through the vehicle simulator; at %.2f s, %.4f m, %.3f m/s in fly\n",
                name, through.touchdown.track_t_s, through.touchdown.position_error_m, through.touchdown.speed_mps, in_fly.time_s,
                in_fly.position_error_m, in_fly.relative_speed_mps);
    ASSERT_TRUE(through.touchdown.reached);
    ASSERT_TRUE(in_fly.reached);
    EXPECT_TRUE(through.touchdown.on_pad && through.touchdown.soft);
    // The plan's end is fixed in time: the touchdown within a tenth of a second of fly's and 0.1
    // m/s of its speed. Its place is the localisation's error then, as the estimator filters it,
    // drawn differently in the two runs (see above): within twice its horizontal sigma (both
    // profiles' white and correlated parts: 2.5 cm per axis, 3.5 cm horizontally).
    const double sigma = std::hypot(config.localisation.position_m, config.localisation.correlated.position_m) * std::sqrt(2.0);
    EXPECT_NEAR(through.touchdown.track_t_s, in_fly.time_s, 0.1);
    EXPECT_NEAR(through.touchdown.position_error_m, in_fly.position_error_m, 2.0 * sigma);
    EXPECT_NEAR(through.touchdown.speed_mps, in_fly.relative_speed_mps, 0.1);
  }
}

}  // namespace
}  // namespace coni::vehicle_sim
