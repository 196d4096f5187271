// The onboard controller's step allocates nothing once it is built, with the estimator on:
// every global operator new in this program is counted, and only the calls into the
// controller (its measurements, IMU samples and steps) are counted, while the simulator
// around it (which may allocate) flies the realistic profile with its outliers, dropouts
// and delays, and a burst of NaN measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <string>

#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "support/counting_new.hpp"
#include "support/straight_pass.hpp"

namespace coni::onboard {
namespace {

using test::straightPass;

TEST(OnboardStep, AllocatesNothingWithTheEstimatorOn) {
  ASSERT_TRUE(test::counterSeesAllocations());
  const mpc::FixedPointWindow point({-1.0, 0.0, 2.0});
  const mpc::FixedPlanWindow plan(straightPass());
  for (const mpc::ReferenceWindow* window : {static_cast<const mpc::ReferenceWindow*>(&point), static_cast<const mpc::ReferenceWindow*>(&plan)}) {
    sim::SimulatorConfig c = sim::loadSimulatorConfig("realistic", "", {{"faults.estimate_nan.start_s", "3"},
                                                                         {"faults.estimate_nan.duration_s", "0.3"}});
    c.motion.type = "circle";
    c.initial_position_N_m = window->at(0.0, false).p_N_m;
    sim::Simulator simulator(c, 6.0);
    simulator.keepImuSamples(true);
    OnboardConfig config = controllerPreset("default");
    config.estimator.enabled = true;
    config.mpc.vz_bound.enabled = true;
    OnboardController controller(config, modelledVehicle(config, c.vehicle), sim::meanCommandDelay_s(c.delay));
    long counted = 0;
    int steps = 0, on_estimator = 0;
    for (int i = 0; i < 600; ++i) {
      const double t = simulator.time_s();
      const std::vector<sim::RelativeMeasurement> arrived = simulator.pollMeasurements();
      const std::vector<sim::ImuSample> samples = simulator.pollImuSamples();
      const sim::RelativeMeasurement newest = simulator.newestMeasurement();
      const mpc::FrameMotion filtered = simulator.imu().filtered();
      const long before = test::allocationCount();
      for (const auto& m : arrived) controller.addMeasurement(m.stamp_s, m.arrival_s, m.state);
      for (const auto& s : samples) {
        mpc::FrameMotion raw;
        raw.specific_force_N_mps2 = s.specific_force_mps2;
        raw.rate_N_radps = s.rate_radps;
        controller.addImu(s.stamp_s, s.arrival_s, raw);
      }
      OnboardStepInfo info;
      const mpc::Command command = controller.step(t, newest.state, filtered, *window, info);
      if (i >= 100) counted += test::allocationCount() - before;  // the first second warms up
      ASSERT_TRUE(command.toVector().allFinite());
      ++steps;
      on_estimator += info.from_estimator;
      simulator.submit(command);
      simulator.advance(0.01);
    }
    EXPECT_EQ(counted, 0);
    EXPECT_GT(on_estimator, steps - 10);
    EXPECT_GT(controller.estimatorCounts()->invalid_inputs, 0);  // the NaN burst was fed and ignored
  }
}

}  // namespace
}  // namespace coni::onboard
