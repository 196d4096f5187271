// MINCO's hot path (solve, energy gradient, adjoint) allocates nothing once sized: every
// global operator new in this program is counted.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>
#include <random>
#include <string>

#include "coni/minco/minco.hpp"
#include "support/counting_new.hpp"
#include "support/uniform.hpp"

namespace coni::minco {
namespace {

TEST(MincoHotPath, AllocatesNothingOnceSized) {
  ASSERT_TRUE(test::counterSeesAllocations());
  std::mt19937_64 engine(3);
  for (bool periodic : {false, true}) {
    const int pieces = 12;
    BoundaryState head, tail;
    tail.position = {3.0, 1.0, 1.0};
    Eigen::Matrix3Xd waypoints = test::uniformMatrix<Eigen::Matrix3Xd>(engine, 3, pieces - 1);
    Eigen::VectorXd durations = Eigen::VectorXd::Constant(pieces, 0.8);
    Eigen::MatrixX3d dF_dc = Eigen::MatrixX3d::Ones(6 * pieces, 3);
    Eigen::VectorXd dF_dT = Eigen::VectorXd::Ones(pieces);
    MinimumJerk minco;
    MinimumJerk::Gradient gradient;
    auto run = [&] {
      if (periodic) minco.solvePeriodic(head.position, waypoints, durations);
      else minco.solve(head, tail, waypoints, durations);
      minco.energyGradient(gradient);
      minco.propagate(dF_dc, dF_dT, gradient);
    };
    run();  // sizes everything
    const long before = test::allocationCount();
    for (int k = 0; k < 20; ++k) {
      durations(k % pieces) += 0.01;
      waypoints(0, k % (pieces - 1)) += 0.01;
      run();
    }
    EXPECT_EQ(test::allocationCount() - before, 0) << (periodic ? "closed" : "open");
    EXPECT_TRUE(gradient.durations.allFinite());
  }
}

}  // namespace
}  // namespace coni::minco
