// The control step allocates nothing once the controller is built: every global operator new
// in this program is counted, and a warm controller's steps must not call it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>
#include <string>

#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "support/counting_new.hpp"

namespace coni::mpc {
namespace {

TEST(ControlStep, AllocatesNothing) {
  ASSERT_TRUE(test::counterSeesAllocations());
  for (const char* solver : {"rti", "sqp"}) {
    ControllerConfig config;
    config.solver = solver;
    Controller controller(config);
    FixedPointWindow window({-1.0, 0.0, 2.0});
    std::vector<StageReference> references(controller.horizon() + 1);
    RelativeState estimate;
    estimate.p_N_m = {-1.3, 0.2, 1.8};
    FrameMotion imu;
    imu.rate_N_radps = {0.0, 0.0, 0.7};
    SolveInfo info;
    window.fill(0.0, config.step_s, false, references);
    controller.step(0.0, estimate, imu, references, info);  // warm up
    const long before = test::allocationCount();
    for (int i = 1; i <= 50; ++i) {
      window.fill(0.01 * i, config.step_s, false, references);
      estimate.p_N_m.x() += 0.001;
      controller.step(0.01 * i, estimate, imu, references, info);
    }
    RelativeState broken = estimate;
    broken.v_N_mps.y() = std::nan("");
    controller.step(0.6, broken, imu, references, info);  // the fallback path too
    EXPECT_EQ(test::allocationCount() - before, 0) << solver;
    EXPECT_EQ(info.status, SolveStatus::kInvalidInput);
  }
}

}  // namespace
}  // namespace coni::mpc
