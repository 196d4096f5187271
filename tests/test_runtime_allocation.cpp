// coni onboard's loop allocates nothing once it runs: every global operator new in this program
// is counted (support/counting_new.cpp) from the loop's first deadline to its last period, over a
// whole mission with --arm and the default preset (the estimator in the loop) against the fake
// vehicle of support/fake_vehicle.hpp, whose thread allocates nothing after construction either.
#include <atomic>
#include <string>

#include <gtest/gtest.h>

#include "coni/link/url.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/runtime/runtime.hpp"
#include "coni/vehicles/vehicle.hpp"
#include "support/counting_new.hpp"
#include "support/fake_vehicle.hpp"

namespace {

using namespace coni;
using namespace coni::runtime;

TEST(RuntimeLoop, AllocatesNothingFromItsFirstDeadlineToItsLast) {
  ASSERT_TRUE(test::counterSeesAllocations());
  const Eigen::Vector3d point(-1.0, 0.0, 1.0);
  test::FakeVehicle fake(point);
  const mpc::FixedPointWindow window(point);
  RuntimeSetup setup;
  setup.links.push_back(link::parseLinkUrl("udpout://127.0.0.1:" + std::to_string(fake.port())));
  setup.config.realtime = false;
  setup.config.heartbeat_period_s = 0.2;
  setup.config.mission.stream_before_switch_s = 0.5;
  setup.config.mission.command_retry_s = 0.2;
  setup.config.mission.start_settle_s = 0.2;
  setup.config.mission.min_thrust_hold_s = 0.3;
  setup.controller = onboard::controllerPreset("default");
  setup.vehicle = vehicles::loadVehicle("paper");
  setup.reference = &window;
  setup.arm = true;
  setup.track_duration_s = 1.0;
  setup.keep_log = true;  // the log's rows too
  std::atomic<int> stop{0};
  long at_start = -1, at_end = -1;
  int transitions = 0;
  fake.start();
  const RuntimeResult r = runOnboard(setup, stop, [&](const RuntimeEvent& e) {
    if (e.kind == RuntimeEventKind::kLoopStarted) at_start = test::allocationCount();
    if (e.kind == RuntimeEventKind::kLoopEnded) at_end = test::allocationCount();
    transitions += e.kind == RuntimeEventKind::kTransition;
  });
  fake.stop();
  ASSERT_GE(at_start, 0);
  ASSERT_GE(at_end, 0);
  EXPECT_EQ(r.phase, Phase::kDone) << abortReasonName(r.reason);
  EXPECT_GT(r.steps, 150u);
  EXPECT_EQ(transitions, 9);  // every phase of the mission ran inside the counted window
  EXPECT_EQ(at_end - at_start, 0) << "allocations in the loop";
}

}  // namespace
