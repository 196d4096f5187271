// coni onboard's loop (runtime/runtime.hpp) over real loopback UDP against a fake PX4, target
// and localisation in a thread (support/fake_vehicle.hpp): a whole mission with --arm (stream,
// switch, arming refused until setpoints streamed, arm, start, track, land, minimum thrust,
// disarm), the setpoints' rate and fields, the heartbeat, TIMESYNC, PX4's own ODOMETRY ignored;
// and an abort on a stale relative state without --arm: the stream stops, no command ever, exit 1.
// Short runs (about 3 s each); the timings are loose bounds, never speed claims.
#include <atomic>
#include <string>

#include <gtest/gtest.h>

#include "coni/link/url.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/runtime/runtime.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/common/files.hpp"
#include "coni/vehicles/vehicle.hpp"
#include "support/fake_vehicle.hpp"

namespace {

using namespace coni;
using namespace coni::runtime;

RuntimeSetup quickSetup(const test::FakeVehicle& fake, const mpc::ReferenceWindow& window, bool arm, const std::string& preset) {
  RuntimeSetup setup;
  setup.links.push_back(link::parseLinkUrl("udpout://127.0.0.1:" + std::to_string(fake.port())));
  RuntimeConfig& c = setup.config;
  c.realtime = false;  // a shared test machine
  c.heartbeat_period_s = 0.2;
  c.mission.stream_before_switch_s = 0.5;
  c.mission.command_retry_s = 0.2;
  c.mission.start_settle_s = 0.2;
  c.mission.min_thrust_hold_s = 0.3;
  c.mission.abort_linger_s = 0.3;
  setup.controller = onboard::controllerPreset(preset);
  setup.vehicle = vehicles::loadVehicle("paper");
  setup.reference = &window;
  setup.arm = arm;
  setup.track_duration_s = 1.0;
  setup.keep_log = true;
  return setup;
}

TEST(RuntimeLoop, AWholeMissionWithArmOverLoopbackUdp) {
  const Eigen::Vector3d point(-1.0, 0.0, 1.0);
  test::FakeVehicle fake(point);
  const mpc::FixedPointWindow window(point);
  const RuntimeSetup setup = quickSetup(fake, window, true, "baseline");
  std::atomic<int> stop{0};
  std::vector<Phase> printed;
  fake.start();
  const RuntimeResult r = runOnboard(setup, stop, [&](const RuntimeEvent& e) {
    if (e.kind == RuntimeEventKind::kTransition) printed.push_back(e.transition.to);
  });
  fake.stop();

  ASSERT_EQ(r.phase, Phase::kDone) << abortReasonName(r.reason);
  EXPECT_EQ(r.exit_code, 0);
  // The loop's figures, for the record (--gtest_output=xml); speed is not asserted here.
  RecordProperty("steps", std::to_string(r.steps));
  RecordProperty("overruns", std::to_string(r.overruns));
  RecordProperty("latency_median_us", std::to_string(r.latency_us.median));
  RecordProperty("latency_p99_us", std::to_string(r.latency_us.p99));
  RecordProperty("cpu_median_us", std::to_string(r.cpu_us.median));
  RecordProperty("cpu_p99_us", std::to_string(r.cpu_us.p99));
  RecordProperty("step_median_us", std::to_string(r.step_us.median));
  const std::vector<Phase> expected = {Phase::kStreaming, Phase::kSwitchingMode, Phase::kArming, Phase::kGoingToStart, Phase::kTracking,
                                       Phase::kLanding, Phase::kMinimumThrust, Phase::kDisarming, Phase::kDone};
  EXPECT_EQ(printed, expected);
  ASSERT_EQ(r.transitions.size(), expected.size());
  // Commands: the mode once, arming refused (setpoints not yet streamed 0.8 s) and retried, disarm.
  ASSERT_GE(fake.commands.size(), 4u);
  EXPECT_EQ(fake.commands.front().command, px4::kCommandDoSetMode);
  EXPECT_EQ(fake.commands.front().param2, 6.0f);
  int arms = 0, disarms = 0;
  for (const auto& c : fake.commands) {
    arms += c.command == px4::kCommandComponentArmDisarm && c.param1 == 1.0f;
    disarms += c.command == px4::kCommandComponentArmDisarm && c.param1 == 0.0f;
  }
  EXPECT_GE(arms, 2);
  EXPECT_EQ(disarms, 1);
  EXPECT_TRUE(fake.saw_done);
  ASSERT_FALSE(r.statustexts.empty());  // PX4 said why it refused to arm
  EXPECT_STREQ(r.statustexts.front().text.data(), "Arming denied: offboard not yet streaming");
  EXPECT_EQ(r.statustexts.front().system_id, 1);
  EXPECT_GE(fake.tracking_s, 0.0);

  // Setpoints: every one well formed, at the control rate from the first to the last.
  EXPECT_EQ(fake.bad_setpoints, 0);
  ASSERT_GT(fake.setpoint_times_s.size(), 100u);
  const double streamed_s = fake.setpoint_times_s.back() - fake.setpoint_times_s.front();
  const double rate_hz = static_cast<double>(fake.setpoint_times_s.size() - 1) / streamed_s;
  EXPECT_LE(rate_hz, 101.0);  // absolute deadlines: never faster than 100 Hz (1 % for the edges)
  EXPECT_GE(rate_hz, 60.0);   // a loaded shared machine (the suite in parallel) may skip deadlines (counted as overruns)
  EXPECT_EQ(r.setpoints_sent, fake.setpoint_times_s.size());
  EXPECT_EQ(fake.setpoint_thrusts.back(), 0.0f);  // minimum thrust after touchdown
  // Heartbeat at its period (0.2 s here), as an onboard controller.
  EXPECT_EQ(fake.bad_heartbeats, 0);
  EXPECT_NEAR(fake.coni_heartbeats, r.duration_s / 0.2, 2.0);
  // Inputs: the localisation and the target accepted, PX4's own ODOMETRY refused as another system's.
  EXPECT_GT(r.counts.relative_states, 50u);
  EXPECT_GT(r.counts.target_imu_samples, 200u);
  EXPECT_GT(r.counts.refused[static_cast<std::size_t>(Refusal::kWrongSystem)], 10u);
  EXPECT_EQ(r.counts.refused[static_cast<std::size_t>(Refusal::kOwnEcho)], 0u);
  EXPECT_TRUE(r.timesync_converged);
  EXPECT_NEAR(r.relative_offset_s, -1.75e9, 0.01);  // UNIX-time stamps: the offset is -UNIX time at our origin plus the latency
  EXPECT_GT(fake.timesync_answers, 5);
  EXPECT_TRUE(r.touchdown.reached);
  EXPECT_TRUE(r.touchdown.on_pad);
  EXPECT_GT(r.tracking_steps, 80u);  // 1 s of tracking at 100 Hz
  EXPECT_LT(r.mean_error_m, 0.01);   // the fake holds the point exactly
  EXPECT_EQ(r.latency_us.count, r.setpoints_sent);
  EXPECT_GT(r.latency_us.median, 0.0);
  EXPECT_EQ(r.log.size(), r.setpoints_sent);
  // The rows make a real flight's log (no truth group) that its reader takes: time increasing, quaternions unit, every value
  // finite but e and e_x0 of the minimum-thrust rows (no step: NaN, which the reader allows there).
  const std::string text = sim::formatFlightLog(r.log, "", sim::FlightLogContent::kOnboard);
  InputLines lines{std::string_view(text)};
  sim::FlightLogRules rules;
  rules.every_column = true;
  rules.version_1 = false;
  rules.truth_required = false;
  sim::FlightLogReader reader(lines, "log", rules);
  EXPECT_FALSE(reader.hasTruth());
  EXPECT_EQ(reader.columns(), sim::flightLogColumns(sim::FlightLogContent::kOnboard));
  std::vector<double> values;
  std::size_t rows = 0;
  while (reader.next(values)) ++rows;
  EXPECT_EQ(rows, r.log.size());
  // The baseline preset has no estimator: every bias column NaN.
  for (const sim::FlightLogRow& row : r.log)
    EXPECT_TRUE(row.bias_N_mps2.array().isNaN().all() && row.world_bias_N_mps2.array().isNaN().all()) << "t " << row.t_s;
}

TEST(RuntimeLoop, AStaleRelativeStateAbortsStopsTheStreamAndSendsNoCommandWithoutArm) {
  const Eigen::Vector3d point(-1.0, 0.0, 1.0);
  test::FakeVehicle fake(point);
  fake.armed = fake.offboard = true;  // a pilot switched
  fake.localisation_stops_after_tracking = true;
  const mpc::FixedPointWindow window(point);
  const RuntimeSetup setup = quickSetup(fake, window, false, "default");  // the estimator in the loop
  std::atomic<int> stop{0};
  fake.start();
  const RuntimeResult r = runOnboard(setup, stop, {});
  fake.stop();

  EXPECT_EQ(r.phase, Phase::kAborted);
  EXPECT_EQ(r.reason, AbortReason::kStaleRelativeState);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(fake.commands.empty());
  EXPECT_EQ(r.commands_sent, 0u);
  ASSERT_GE(fake.abort_s, 0.0);
  // Stale 0.25 s after the last measurement (0.3 s into tracking): the abort 0.55 s into tracking.
  EXPECT_NEAR(fake.abort_s - fake.tracking_s, 0.55, 0.05);
  // Nothing streamed after the abort (a datagram sent before its STATUSTEXT may arrive after it: 2 ms).
  EXPECT_LT(fake.setpoint_times_s.back(), fake.abort_s + 0.002);
  // The heartbeat went on through the linger.
  EXPECT_GE(r.heartbeats_sent, 5u);
  // The default preset's estimator: its biases logged on the steps it gave x0 (the rows while
  // measurements came), both parts finite together (the world state is on).
  std::size_t with_bias = 0;
  for (const sim::FlightLogRow& row : r.log) {
    EXPECT_EQ(row.bias_N_mps2.allFinite(), row.world_bias_N_mps2.allFinite()) << "t " << row.t_s;
    with_bias += row.bias_N_mps2.allFinite();
  }
  EXPECT_GT(with_bias, 20u);  // tracking ran 0.3 s on measurements before they stopped
}

}  // namespace
