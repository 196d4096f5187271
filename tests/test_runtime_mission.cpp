// coni onboard's mission (runtime/mission.hpp) without I/O: every phase in order with and
// without --arm, every abort with its one reaction (the stream stops at once, a CRITICAL
// STATUSTEXT naming it, no command after it, exit 1 after the linger), the retries of a refused
// arming, and the property that no arm, disarm or mode command comes without --arm over
// randomised input sequences.
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "coni/px4/modes.hpp"
#include "coni/runtime/guidance_windows.hpp"
#include "coni/runtime/mission.hpp"

namespace {

using namespace coni;
using namespace coni::runtime;

constexpr double kDt = 0.01;

std::string text(const mavlink::Statustext& s) { return std::string(s.text.data(), strnlen(s.text.data(), s.text.size())); }

RuntimeConfig quickConfig() {
  RuntimeConfig c;
  c.mission.stream_before_switch_s = 0.5;
  c.mission.start_settle_s = 0.2;
  c.mission.min_thrust_hold_s = 0.5;
  c.mission.abort_linger_s = 0.3;
  return c;
}

// A mission fed fresh inputs every 10 ms; the test moves the quadrotor and the autopilot's state.
struct Harness {
  explicit Harness(bool arm, bool lands = false, RuntimeConfig c = quickConfig()) : config(c), mission(setup(arm, lands), c) {
    in.have_relative = in.have_imu = in.have_heartbeat = true;
    in.relative_clock_valid = in.imu_clock_valid = true;
    in.p_N_m = {-1.0, 0.0, 0.0};  // on the deck beside the pad... of a real target: at height 0
  }
  static MissionSetup setup(bool arm, bool lands) {
    MissionSetup s;
    s.arm = arm;
    s.start_N_m = {-1.0, 0.0, 1.0};
    s.end_N_m = lands ? Eigen::Vector3d::Zero() : Eigen::Vector3d(-1.0, 0.0, 1.0);
    s.track_duration_s = 1.0;
    s.reference_lands = lands;
    return s;
  }
  // One tick with inputs stamped 20 ms ago; returns its actions (copied: the next call reuses them).
  MissionActions tick() {
    in.now_s = t;
    if (fresh) in.relative_stamp_s = t - 0.02;
    if (fresh_imu) in.imu_stamp_s = t - 0.005;
    if (heartbeats) in.heartbeat_arrival_s = t;
    MissionActions a = mission.tick(in);
    record(a);
    if (a.guidance != Guidance::kNone && a.guidance != Guidance::kMinimumThrust) {
      MissionActions b = mission.checkStep(t, step);
      record(b);
      if (b.transition) a = b;
    }
    t += kDt;
    in.non_finite_relative = in.non_finite_imu = false;
    return a;
  }
  void record(const MissionActions& a) {
    if (a.command) commands.push_back(*a.command);
    if (a.transition) {
      EXPECT_TRUE(a.text.has_value()) << "every transition sends its STATUSTEXT";
      texts.push_back(text(*a.text));
      severities.push_back(a.text->severity);
    }
    if (a.command) {
      // The autopilot answers, accepting (unless told to refuse).
      mavlink::CommandAck ack;
      ack.command = a.command->command;
      ack.result = static_cast<std::uint8_t>(refuse_arming > 0 && a.command->command == px4::kCommandComponentArmDisarm && a.command->param1 == 1.0f
                                                 ? (--refuse_arming, px4::CommandResult::kTemporarilyRejected)
                                                 : px4::CommandResult::kAccepted);
      if (autopilot_answers) {
        mission.onCommandAck(ack, t);
        if (ack.result == static_cast<std::uint8_t>(px4::CommandResult::kAccepted)) {
          if (ack.command == px4::kCommandDoSetMode) in.offboard = true;
          if (ack.command == px4::kCommandComponentArmDisarm) in.armed = a.command->param1 == 1.0f;
        }
      }
    }
  }
  // Ticks until `phase` (false after max_s).
  bool runUntil(Phase phase, double max_s = 30.0) {
    const double end = t + max_s;
    while (t < end) {
      tick();
      if (mission.phase() == phase) return true;
      if (mission.phase() == Phase::kAborted && phase != Phase::kAborted) return false;
    }
    return false;
  }
  // Drives the quadrotor as a perfect follower: at the start when asked to go there, down on
  // the pad when landing.
  bool flyTo(Phase phase, double max_s = 30.0) {
    const double end = t + max_s;
    while (t < end) {
      const Phase now = mission.phase();
      if (now == Phase::kGoingToStart || now == Phase::kTracking) in.p_N_m = mission.setup().start_N_m;
      if (now == Phase::kLanding || (now == Phase::kTracking && mission.setup().reference_lands && t > *mission.trackingStart_s() + 0.5))
        in.p_N_m = {0.01, 0.0, 0.03};
      tick();
      if (mission.phase() == phase) return true;
      if (mission.phase() == Phase::kAborted && phase != Phase::kAborted) return false;
    }
    return false;
  }

  RuntimeConfig config;
  Mission mission;
  MissionInputs in;
  StepCheck step;
  double t = 100.0;  // the monotonic clock's origin is arbitrary
  bool fresh = true, fresh_imu = true, heartbeats = true, autopilot_answers = true;
  int refuse_arming = 0;
  std::vector<mavlink::CommandLong> commands;
  std::vector<std::string> texts;
  std::vector<std::uint8_t> severities;
};

std::vector<Phase> phasesOf(const Mission& m) {
  std::vector<Phase> phases;
  for (const Transition& t : m.transitions()) phases.push_back(t.to);
  return phases;
}

TEST(Mission, WithArmItSwitchesArmsTracksLandsAndDisarmsCheckingEachAck) {
  Harness h(true);
  ASSERT_TRUE(h.flyTo(Phase::kDone));
  EXPECT_EQ(phasesOf(h.mission), (std::vector<Phase>{Phase::kStreaming, Phase::kSwitchingMode, Phase::kArming, Phase::kGoingToStart,
                                                     Phase::kTracking, Phase::kLanding, Phase::kMinimumThrust, Phase::kDisarming,
                                                     Phase::kDone}));
  ASSERT_EQ(h.commands.size(), 3u);
  EXPECT_EQ(h.commands[0].command, px4::kCommandDoSetMode);
  EXPECT_EQ(h.commands[0].param1, 1.0f);
  EXPECT_EQ(h.commands[0].param2, 6.0f);
  EXPECT_EQ(h.commands[1].command, px4::kCommandComponentArmDisarm);
  EXPECT_EQ(h.commands[1].param1, 1.0f);
  EXPECT_EQ(h.commands[2].param1, 0.0f);
  EXPECT_EQ(h.texts[4], "coni: tracking");
  EXPECT_EQ(h.texts.back(), "coni: done");
  for (std::uint8_t s : h.severities) EXPECT_EQ(s, px4::kSeverityInfo);
  const MissionActions last = h.tick();
  EXPECT_TRUE(last.finished);
  EXPECT_EQ(last.exit_code, 0);
  EXPECT_TRUE(h.mission.touchdown().reached);
  EXPECT_TRUE(h.mission.touchdown().on_pad);
}

TEST(Mission, StreamingStartsBeforeTheModeSwitchAndTheSetpointsFollowThePhase) {
  Harness h(true);
  ASSERT_TRUE(h.runUntil(Phase::kStreaming));
  const double streaming_at = h.t - kDt;
  EXPECT_EQ(h.tick().guidance, Guidance::kHoldHere);  // where it is, until it engages
  ASSERT_TRUE(h.runUntil(Phase::kSwitchingMode));
  // PX4 refuses OFFBOARD arming until setpoints have streamed: the switch waits stream_before_switch_s.
  EXPECT_NEAR(h.t - kDt - streaming_at, h.config.mission.stream_before_switch_s, kDt + 1e-9);
  ASSERT_TRUE(h.flyTo(Phase::kTracking));
  const MissionActions tracking = h.tick();
  EXPECT_EQ(tracking.guidance, Guidance::kReference);
  EXPECT_NEAR(tracking.guidance_time_s, kDt, 1e-9);  // tracking's instant is the reference's time 0
  ASSERT_TRUE(h.flyTo(Phase::kMinimumThrust));
  EXPECT_EQ(h.tick().guidance, Guidance::kMinimumThrust);
}

// A pilot may switch to OFFBOARD metres from the reference's start: the stream held the vehicle
// where it was until then, and going to start is a straight line from there at
// transfer_speed_mps, not a step that the controller would chase at full thrust.
TEST(Mission, GoingToStartIsAStraightLineFromWhereItEngagedAtTheTransferSpeed) {
  Harness h(false);
  ASSERT_TRUE(h.runUntil(Phase::kWaitingForPilot));
  const Eigen::Vector3d engaged_at(-4.0, 1.0, 2.0);  // 3.2 m from the start (-1, 0, 1)
  h.in.p_N_m = engaged_at;
  EXPECT_EQ(h.tick().guidance, Guidance::kHoldHere);
  h.in.armed = h.in.offboard = true;
  const MissionActions engaged = h.tick();
  ASSERT_EQ(h.mission.phase(), Phase::kGoingToStart);
  EXPECT_EQ(engaged.guidance, Guidance::kToStart);
  EXPECT_EQ(h.mission.transferFrom(), engaged_at);
  const double length_m = (h.mission.setup().start_N_m - engaged_at).norm();
  EXPECT_NEAR(h.mission.transferDuration_s(), length_m / h.config.mission.transfer_speed_mps, 1e-12);
  // The window the runtime flies it on: at the transfer speed along the line, then held.
  StraightLineWindow line(h.config.mission.transfer_speed_mps);
  line.begin(engaged_at, h.mission.setup().start_N_m, 10.0);
  EXPECT_NEAR((line.at(10.0, false).p_N_m - engaged_at).norm(), 0.0, 1e-12);
  const mpc::StageReference halfway = line.at(10.0 + 0.5 * h.mission.transferDuration_s(), false);
  EXPECT_NEAR((halfway.p_N_m - 0.5 * (engaged_at + h.mission.setup().start_N_m)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(halfway.v_N_mps.norm(), h.config.mission.transfer_speed_mps, 1e-12);
  const mpc::StageReference after = line.at(10.0 + h.mission.transferDuration_s() + 1.0, false);
  EXPECT_NEAR((after.p_N_m - h.mission.setup().start_N_m).norm(), 0.0, 1e-12);
  EXPECT_EQ(after.v_N_mps, Eigen::Vector3d::Zero());
  // Not reached is counted from the transfer's end, not from the engagement.
  for (double t = 0.0; t < h.mission.transferDuration_s() + 0.5 * h.config.mission.start_timeout_s; t += kDt) h.tick();
  EXPECT_EQ(h.mission.phase(), Phase::kGoingToStart);
}

TEST(Mission, WithoutArmItWaitsForThePilotAndSendsNoCommand) {
  Harness h(false);
  ASSERT_TRUE(h.runUntil(Phase::kWaitingForPilot));
  for (int i = 0; i < 100; ++i) EXPECT_EQ(h.tick().guidance, Guidance::kHoldHere);  // streams while it waits
  EXPECT_EQ(h.mission.phase(), Phase::kWaitingForPilot);
  h.in.armed = h.in.offboard = true;  // the pilot switches
  ASSERT_TRUE(h.flyTo(Phase::kDone));
  EXPECT_EQ(phasesOf(h.mission), (std::vector<Phase>{Phase::kStreaming, Phase::kWaitingForPilot, Phase::kGoingToStart,
                                                     Phase::kTracking, Phase::kLanding, Phase::kMinimumThrust, Phase::kDone}));
  EXPECT_TRUE(h.commands.empty());
}

TEST(Mission, AReferenceThatLandsTouchesDownWithoutADescentAfterIt) {
  Harness h(false, true);
  h.in.armed = h.in.offboard = true;
  ASSERT_TRUE(h.flyTo(Phase::kDone));
  EXPECT_EQ(phasesOf(h.mission), (std::vector<Phase>{Phase::kStreaming, Phase::kWaitingForPilot, Phase::kGoingToStart,
                                                     Phase::kTracking, Phase::kMinimumThrust, Phase::kDone}));
}

TEST(Mission, ArmingRefusedAfterBootIsRetriedWithinItsBound) {
  Harness h(true);
  h.refuse_arming = 2;  // "Preflight Fail: heading estimate not stable", twice
  ASSERT_TRUE(h.flyTo(Phase::kGoingToStart));
  int arms = 0;
  for (const auto& c : h.commands) arms += c.command == px4::kCommandComponentArmDisarm && c.param1 == 1.0f;
  EXPECT_EQ(arms, 3);
}

TEST(Mission, ArmingRefusedBeyondItsBoundAborts) {
  RuntimeConfig c = quickConfig();
  c.mission.arm_timeout_s = 2.0;
  Harness h(true, false, c);
  h.refuse_arming = 1000;
  ASSERT_TRUE(h.runUntil(Phase::kAborted));
  EXPECT_EQ(h.mission.abortReason(), AbortReason::kArmingRefused);
  int arms = 0;
  for (const auto& x : h.commands) arms += x.command == px4::kCommandComponentArmDisarm;
  EXPECT_GE(arms, 2);  // one a command_retry_s (1 s) in 2 s
  EXPECT_LE(arms, 3);
}

// Each abort: how to cause it after reaching `phase`, and the reason expected.
struct AbortCase {
  const char* name;
  bool arm;
  Phase phase;
  std::function<void(Harness&)> cause;
  AbortReason reason;
};

TEST(Mission, EveryAbortStopsTheStreamSendsItsCriticalTextAndExitsOneAfterTheLinger) {
  const std::vector<AbortCase> cases = {
      {"signal", false, Phase::kTracking, [](Harness& h) { h.in.stop_signals = 1; }, AbortReason::kSignal},
      {"stale-relative", false, Phase::kTracking, [](Harness& h) { h.fresh = false; }, AbortReason::kStaleRelativeState},
      {"stale-imu", false, Phase::kGoingToStart, [](Harness& h) { h.fresh_imu = false; },
       AbortReason::kStaleTargetImu},
      {"nan-relative", false, Phase::kTracking, [](Harness& h) { h.in.non_finite_relative = true; }, AbortReason::kNonFiniteRelativeState},
      {"nan-imu", false, Phase::kStreaming, [](Harness& h) { h.in.non_finite_imu = true; }, AbortReason::kNonFiniteTargetImu},
      {"autopilot-lost", false, Phase::kWaitingForPilot, [](Harness& h) { h.heartbeats = false; }, AbortReason::kAutopilotLost},
      {"diverged-resets", false, Phase::kTracking, [](Harness& h) { h.step.diverging_resets = 3; }, AbortReason::kEstimatorDiverged},
      {"diverged-x0", false, Phase::kTracking, [](Harness& h) { h.step.x0_from_measurement_m = 1.5; }, AbortReason::kEstimatorDiverged},
      {"diverged-fallbacks", false, Phase::kTracking, [](Harness& h) { h.step.fallback = true; }, AbortReason::kEstimatorDiverged},
      {"nan-command", false, Phase::kTracking, [](Harness& h) { h.step.command_finite = false; }, AbortReason::kNonFiniteCommand},
      {"geofence-radius", false, Phase::kTracking, [](Harness& h) { h.in.p_N_m = {7.0, 0.0, 1.0}; }, AbortReason::kGeofence},
      {"geofence-floor", false, Phase::kGoingToStart, [](Harness& h) { h.in.p_N_m = {-1.0, 0.0, -0.8}; }, AbortReason::kGeofence},
      {"left-offboard", false, Phase::kTracking, [](Harness& h) { h.in.offboard = false; }, AbortReason::kLeftOffboard},
      {"disarmed-in-flight", false, Phase::kLanding, [](Harness& h) { h.in.armed = false; }, AbortReason::kLeftOffboard},
      {"no-pilot", false, Phase::kWaitingForPilot, [](Harness& h) { h.in.armed = h.in.offboard = false; }, AbortReason::kNoPilot},
      {"mode-refused", true, Phase::kStreaming, [](Harness& h) { h.autopilot_answers = false; }, AbortReason::kModeSwitchRefused},
      {"start-not-reached", false, Phase::kGoingToStart, [](Harness& h) { h.in.p_N_m = {-3.0, 0.0, 1.0}; }, AbortReason::kStartNotReached},
      {"no-touchdown", false, Phase::kLanding, [](Harness& h) { h.in.p_N_m = {-1.0, 0.0, 1.0}; }, AbortReason::kNoTouchdown},
      {"disarm-refused", true, Phase::kDisarming, [](Harness& h) { h.autopilot_answers = false; }, AbortReason::kDisarmRefused},
  };
  for (const AbortCase& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h(c.arm);
    if (!c.arm) h.in.armed = h.in.offboard = c.phase != Phase::kWaitingForPilot;
    if (c.phase == Phase::kDisarming) h.autopilot_answers = true;
    // Reach the phase, then hold the quadrotor where that phase leaves it while the cause acts.
    ASSERT_TRUE(c.phase == Phase::kStreaming || c.phase == Phase::kWaitingForPilot ? h.runUntil(c.phase) : h.flyTo(c.phase));
    if (c.phase == Phase::kDisarming) h.in.armed = true;  // the autopilot stays armed: disarm refused
    c.cause(h);
    const std::size_t commands_before = h.commands.size();
    MissionActions aborted;
    for (int i = 0; i < 20000 && h.mission.phase() != Phase::kAborted; ++i) {
      if (c.reason == AbortReason::kNoPilot) h.in.armed = h.in.offboard = false;
      aborted = h.tick();
    }
    ASSERT_EQ(h.mission.phase(), Phase::kAborted);
    EXPECT_EQ(h.mission.abortReason(), c.reason);
    EXPECT_EQ(aborted.guidance, Guidance::kNone) << "the stream stops in the tick that aborts";
    std::string expected = std::string("coni: abort: ") + abortReasonName(c.reason);
    for (char& ch : expected)
      if (ch == '-') ch = ' ';
    EXPECT_EQ(h.texts.back(), expected);
    EXPECT_EQ(h.severities.back(), px4::kSeverityCritical);
    // No command after (a command sent in the aborting tick itself would be before it: none are).
    const std::size_t commands_at_abort = h.commands.size();
    int ticks = 0;
    MissionActions after;
    do {
      after = h.tick();
      ++ticks;
      EXPECT_EQ(after.guidance, Guidance::kNone);
    } while (!after.finished && ticks < 1000);
    EXPECT_EQ(h.commands.size(), commands_at_abort);
    (void)commands_before;
    EXPECT_EQ(after.exit_code, 1);
    EXPECT_NEAR(ticks * kDt, h.config.mission.abort_linger_s, 2 * kDt);
  }
}

TEST(Mission, NoInputsWithinTheTimeoutAborts) {
  Harness h(false);
  h.in.have_relative = false;
  ASSERT_TRUE(h.runUntil(Phase::kAborted, 20.0));
  EXPECT_EQ(h.mission.abortReason(), AbortReason::kNoInputs);
  EXPECT_NEAR(h.mission.transitions().back().t_s - 100.0, h.config.mission.wait_inputs_timeout_s, 2 * kDt);
}

TEST(Mission, ASignalDuringTheLingerEndsItAtOnce) {
  Harness h(false);
  ASSERT_TRUE(h.runUntil(Phase::kStreaming));
  h.in.stop_signals = 1;
  h.tick();
  ASSERT_EQ(h.mission.phase(), Phase::kAborted);
  EXPECT_FALSE(h.tick().finished);
  h.in.stop_signals = 2;
  EXPECT_TRUE(h.tick().finished);
}

// The property: without --arm, whatever arrives, no COMMAND_LONG is ever produced; with it,
// one is produced only in switching-mode, arming and disarming.
TEST(Mission, NoArmOrModeCommandWithoutArmOverRandomisedInputs) {
  for (const bool arm : {false, true}) {
    int engaged = 0;  // runs that reached going-to-start: the sequences exercise the flight's phases too
    for (std::uint64_t seed = 1; seed <= 60; ++seed) {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      Harness h(arm);
      for (int i = 0; i < 3000 && h.mission.phase() != Phase::kDone; ++i) {
        // Random walks of everything the mission reads, biased so that runs get far.
        if (u(rng) < 0.02) h.in.armed = !h.in.armed;
        if (u(rng) < 0.02) h.in.offboard = !h.in.offboard;
        if (u(rng) < 0.3) h.in.p_N_m = u(rng) < 0.5 ? h.mission.setup().start_N_m : Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, 2 * u(rng) - 0.2);
        h.in.v_N_mps = u(rng) < 0.8 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(u(rng), 0.0, 0.0);
        h.fresh = u(rng) < 0.995;
        h.fresh_imu = u(rng) < 0.995;
        h.heartbeats = u(rng) < 0.999;
        h.in.non_finite_relative = u(rng) < 0.0005;
        h.step.fallback = u(rng) < 0.05;
        h.autopilot_answers = u(rng) < 0.7;
        if (u(rng) < 0.0003) h.in.stop_signals += 1;
        const Phase before = h.mission.phase();
        const MissionActions a = h.tick();
        if (a.command) {
          EXPECT_TRUE(arm) << "seed " << seed;
          EXPECT_TRUE(before == Phase::kSwitchingMode || before == Phase::kArming || before == Phase::kDisarming) << phaseName(before);
        }
        if (h.mission.phase() == Phase::kAborted && a.finished) break;
      }
      if (!arm) {
        EXPECT_TRUE(h.commands.empty()) << "seed " << seed;
      }
      for (const Transition& t : h.mission.transitions()) engaged += t.to == Phase::kGoingToStart;
    }
    EXPECT_GE(engaged, 10);
  }
}

}  // namespace
