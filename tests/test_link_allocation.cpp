// The link room's hot path allocates nothing after construction: sending and polling frames
// between two endpoints over loopback UDP, and both clocks (link/, docs/link.md).
#include <gtest/gtest.h>

#include "coni/link/clock.hpp"
#include "coni/link/endpoint.hpp"
#include "support/counting_new.hpp"

namespace coni::link {
namespace {

TEST(LinkAllocation, SendPollAndTheClocksAllocateNothing) {
  ASSERT_TRUE(test::counterSeesAllocations());
  const LinkUrl in_url = parseLinkUrl("udpin://127.0.0.1:0");
  Endpoint vehicle(std::span(&in_url, 1), 1, 1);
  const LinkUrl out_url = parseLinkUrl("udpout://127.0.0.1:" + std::to_string(vehicle.link(0).localPort()));
  Endpoint onboard(std::span(&out_url, 1), 42, 191);
  TimesyncClock timesync;
  ArrivalClock arrival;
  int received = 0;
  int replies = 0;
  const long before = test::allocationCount();
  for (int i = 0; i < 500; ++i) {
    mavlink::Odometry odometry;
    odometry.time_usec = static_cast<std::uint64_t>(i) * 10000;
    onboard.send(odometry);
    const double deadline_s = monotonicNow_s() + 2.0;
    const int want = received + 1;
    while (received < want && vehicle.waitReadable(deadline_s)) {
      vehicle.poll([&](const mavlink::Frame& frame, std::size_t, double arrival_s) {
        mavlink::Odometry back;
        if (!mavlink::decode(frame, back)) return;
        arrival.observe(1e-6 * static_cast<double>(back.time_usec), arrival_s);
        ++received;
      });
    }
    // A TIMESYNC exchange in injected time with a peer 40 s behind us and 1 ms of round trip.
    const double now_s = 100.0 + 0.1 * i;
    if (const auto request = timesync.request(now_s)) {
      const auto answer = TimesyncClock().receive(*request, now_s + 0.0005 - 40.0);  // on the stack: no allocation
      replies += answer.has_value();
      if (answer) timesync.receive(*answer, now_s + 0.001);
    }
  }
  EXPECT_EQ(test::allocationCount() - before, 0);
  EXPECT_EQ(received, 500);  // the loop did the work it claims
  EXPECT_TRUE(arrival.valid());
  EXPECT_TRUE(timesync.converged());
  EXPECT_EQ(replies, 500);
}

}  // namespace
}  // namespace coni::link
