// MINCO's hot path (solve, energy gradient, adjoint) allocates nothing once sized: every
// global operator new in this program is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "coni/minco/minco.hpp"

namespace {
std::atomic<long> allocations{0};
}

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace coni::minco {
namespace {

TEST(MincoHotPath, AllocatesNothingOnceSized) {
  {  // the counter sees allocations at all
    const long probe = allocations.load();
    std::string text(100, 'x');
    volatile char c = text[50];
    (void)c;
    ASSERT_GT(allocations.load(), probe);
  }
  for (bool periodic : {false, true}) {
    const int pieces = 12;
    BoundaryState head, tail;
    tail.position = {3.0, 1.0, 1.0};
    Eigen::Matrix3Xd waypoints = Eigen::Matrix3Xd::Random(3, pieces - 1);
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
    const long before = allocations.load();
    for (int k = 0; k < 20; ++k) {
      durations(k % pieces) += 0.01;
      waypoints(0, k % (pieces - 1)) += 0.01;
      run();
    }
    EXPECT_EQ(allocations.load() - before, 0) << (periodic ? "closed" : "open");
    EXPECT_TRUE(gradient.durations.allFinite());
  }
}

}  // namespace
}  // namespace coni::minco
