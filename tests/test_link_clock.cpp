// The link room's clocks (link/clock.hpp, docs/link.md) on synthetic streams with injected
// times: a known offset, seeded random latencies, a simulated TIMESYNC peer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>

#include "coni/common/error.hpp"
#include "coni/link/clock.hpp"

namespace coni::link {
namespace {

TEST(LinkClock, MonotonicNowNeverGoesBack) {
  double last_s = monotonicNow_s();
  for (int i = 0; i < 1000; ++i) {
    const double now_s = monotonicNow_s();
    EXPECT_GE(now_s, last_s);
    last_s = now_s;
  }
}

// A source stamping at 100 Hz; each sample arrives after 2 ms plus an exponential latency of
// mean 3 ms. local = stamp + offset.
struct Stream {
  double offset_s;
  double stamp0_s;
  std::mt19937_64 random{31};
  std::exponential_distribution<double> extra{1.0 / 0.003};
  static constexpr double kMinLatency_s = 0.002;
  int n = 0;
  double latency_s = 0.0;
  // The next (stamp, arrival).
  std::pair<double, double> next() {
    const double stamp_s = stamp0_s + 0.01 * n++;
    latency_s = kMinLatency_s + extra(random);
    return {stamp_s, stamp_s + offset_s + latency_s};
  }
};

// The estimate is the offset plus the smallest latency of the window: between the offset plus
// the 2 ms floor and the floor plus 0.5 ms (over ~190 samples of a 2 s window, the smallest
// exponential of mean 3 ms passes 0.5 ms with probability exp(-190 * 0.5 / 3) < 1e-13), to
// within the stamps' rounding as doubles (a quarter microsecond for UNIX seconds).
void expectOffsetTracked(double stamp0_s, double offset_s) {
  Stream stream{offset_s, stamp0_s};
  ArrivalClock clock;
  for (int i = 0; i < 1000; ++i) {
    const auto [stamp_s, arrival_s] = stream.next();
    clock.observe(stamp_s, arrival_s);
    if (i < 300) continue;  // the first window
    ASSERT_TRUE(clock.valid());
    const double bias_s = clock.offset_s() - offset_s;
    EXPECT_GE(bias_s, Stream::kMinLatency_s - 1e-6) << i;
    EXPECT_LE(bias_s, Stream::kMinLatency_s + 0.0005) << i;
    // A latency computed through the clock is short by the same bias: never negative.
    EXPECT_GE(arrival_s - clock.toLocal_s(stamp_s), -1e-6);
  }
  EXPECT_EQ(clock.resets(), 0u);
}

TEST(LinkClock, ArrivalClockFindsTheOffsetOfBootTimeStamps) {
  expectOffsetTracked(/*stamp0_s=*/12.5, /*offset_s=*/3456.789);  // the source booted later than we did
}

TEST(LinkClock, ArrivalClockFindsTheOffsetOfUnixTimeStamps) {
  expectOffsetTracked(/*stamp0_s=*/1.7e9, /*offset_s=*/3456.789 - 1.7e9);
}

TEST(LinkClock, ArrivalClockIsNotValidBeforeMinSamples) {
  ArrivalClock clock({.min_samples = 10});
  for (int i = 0; i < 9; ++i) clock.observe(0.01 * i, 100.0 + 0.01 * i + 0.001);
  EXPECT_FALSE(clock.valid());
  clock.observe(0.09, 100.091);
  EXPECT_TRUE(clock.valid());
  EXPECT_NEAR(clock.offset_s(), 100.001, 1e-9);
}

TEST(LinkClock, ArrivalClockResetsOnAJumpAndFollowsTheNewOffset) {
  Stream stream{/*offset_s=*/50.0, /*stamp0_s=*/800.0};
  ArrivalClock clock;
  for (int i = 0; i < 500; ++i) {
    const auto [stamp_s, arrival_s] = stream.next();
    clock.observe(stamp_s, arrival_s);
  }
  // The source reboots: its stamps restart at 0.3 s, so the offset grows by ~805 s.
  stream.offset_s += 800.0 + 0.01 * stream.n - 0.3;
  stream.stamp0_s = 0.3 - 0.01 * stream.n;
  for (int i = 0; i < 500; ++i) {
    const auto [stamp_s, arrival_s] = stream.next();
    clock.observe(stamp_s, arrival_s);
    if (i == 0) {
      EXPECT_EQ(clock.resets(), 1u);
      EXPECT_FALSE(clock.valid());
      EXPECT_NEAR(clock.offset_s(), stream.offset_s + stream.latency_s, 1e-9);  // the one new sample
    }
  }
  EXPECT_EQ(clock.resets(), 1u);
  EXPECT_GE(clock.offset_s() - stream.offset_s, Stream::kMinLatency_s - 1e-9);
  EXPECT_LE(clock.offset_s() - stream.offset_s, Stream::kMinLatency_s + 0.0005);
  // A UNIX clock stepped forward by 10 s: the stamps run ahead of the estimate.
  stream.stamp0_s += 10.0;
  stream.offset_s -= 10.0;
  for (int i = 0; i < 300; ++i) {
    const auto [stamp_s, arrival_s] = stream.next();
    clock.observe(stamp_s, arrival_s);
  }
  EXPECT_EQ(clock.resets(), 2u);
  EXPECT_LE(std::abs(clock.offset_s() - stream.offset_s - Stream::kMinLatency_s), 0.0005);
}

TEST(LinkClock, ArrivalClockIgnoresALateArrival) {
  Stream stream{/*offset_s=*/-20.0, /*stamp0_s=*/100.0};
  ArrivalClock clock;  // jump_s = 0.5
  for (int i = 0; i < 300; ++i) {
    const auto [stamp_s, arrival_s] = stream.next();
    clock.observe(stamp_s, arrival_s);
  }
  const auto [stamp_s, arrival_s] = stream.next();
  clock.observe(stamp_s, arrival_s + 1.5);  // a sample held up 1.5 s: latency, not a jump
  EXPECT_EQ(clock.resets(), 0u);
  EXPECT_GE(clock.offset_s() - stream.offset_s, Stream::kMinLatency_s - 1e-9);
  EXPECT_LE(clock.offset_s() - stream.offset_s, Stream::kMinLatency_s + 0.0005);
}

// Alone, a clock names the field of its own config; under the runtime config (a section),
// the checker puts the section's path in front once (test_runtime: arrival_clock.window_s).
TEST(LinkClock, ConfigsRefuseBadValuesNamingFieldAndValue) {
  try {
    ArrivalClock clock({.window_s = -1.0});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "window_s: must be > 0, got -1");
  }
  EXPECT_THROW(TimesyncClock({.min_samples = 65}), InputError);
  EXPECT_THROW(TimesyncClock({.max_rtt_s = 0.0}), InputError);
}

// A TIMESYNC peer as PX4 is: its clock is ours minus offset, it answers each request after an
// uplink delay, its reply arrives after a downlink delay; the two are random and asymmetric
// (up 1 ms + exp(mean 2 ms), down 0.5 ms + exp(mean 5 ms)).
struct Peer {
  double offset_s;  // local = remote + offset
  std::mt19937_64 random{41};
  std::exponential_distribution<double> up{1.0 / 0.002};
  std::exponential_distribution<double> down{1.0 / 0.005};
  struct Exchange {
    double arrival_s, rtt_s, asymmetry_s;  // asymmetry: down - up
  };
  std::deque<Exchange> done{};
  // Sends our request at local time sent_s through the clock; returns the local time now.
  double exchange(TimesyncClock& clock, const mavlink::Timesync& request, double sent_s) {
    const double u = 0.001 + up(random);
    const double d = 0.0005 + down(random);
    TimesyncClock peer_side;  // PX4's answer: tc1 = its time, ts1 ours
    const auto reply = peer_side.receive(request, sent_s + u - offset_s);
    const double arrival_s = sent_s + u + d;
    EXPECT_TRUE(reply.has_value());
    EXPECT_EQ(reply->ts1_ns, request.ts1_ns);
    EXPECT_FALSE(clock.receive(*reply, arrival_s).has_value());
    done.push_back({arrival_s, u + d, d - u});
    return arrival_s;
  }
};

TEST(LinkTimesync, AnswersThePeersRequestWithOurTimeAndTheirsEchoed) {
  TimesyncClock clock;
  const auto reply = clock.receive({.tc1_ns = 0, .ts1_ns = 123456789}, 10.5, 1, 1);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->tc1_ns, 10'500'000'000);
  EXPECT_EQ(reply->ts1_ns, 123456789);
  EXPECT_EQ(reply->target_system, 1);
  EXPECT_EQ(reply->target_component, 1);
  EXPECT_EQ(clock.stats().requests_answered, 1u);
}

TEST(LinkTimesync, RequestsAtTheChosenRate) {
  TimesyncClock clock({.request_period_s = 0.1});
  int requests = 0;
  for (int i = 0; i <= 1000; ++i) requests += clock.request(5.0 + 0.001 * i).has_value();  // 1 s at 1 kHz
  EXPECT_EQ(requests, 11);  // 5.0, 5.1, ..., 6.0
  const auto request = TimesyncClock().request(7.25);
  ASSERT_TRUE(request.has_value());
  EXPECT_EQ(request->tc1_ns, 0);
  EXPECT_EQ(request->ts1_ns, 7'250'000'000);
}

TEST(LinkTimesync, ConvergesOnTheOffsetWithinHalfTheRoundTripsAsymmetry) {
  const TimesyncConfig config;  // 10 Hz, RTT up to 20 ms, a 2 s window, 5 samples
  for (const double offset_s : {1234.5678, -1.7e9 + 9000.0}) {  // a peer in boot time, one in UNIX time
    TimesyncClock clock(config);
    Peer peer{offset_s};
    double now_s = 9000.0;
    EXPECT_FALSE(clock.converged());
    for (int i = 0; i < 100; ++i, now_s += 0.1) {
      const auto request = clock.request(now_s);
      ASSERT_TRUE(request.has_value());
      const double after_s = peer.exchange(clock, *request, now_s);
      while (!peer.done.empty() && peer.done.front().arrival_s < after_s - config.window_s) peer.done.pop_front();
      if (i + 1 < config.min_samples) {
        EXPECT_FALSE(clock.converged()) << i;
        continue;
      }
      // Some replies are over 20 ms and refused; the rest fill the window.
      EXPECT_TRUE(clock.converged()) << i;
      // The estimate is the window's smallest-RTT exchange: its error is half that exchange's
      // asymmetry (to the ns rounding of the stamps, and a quarter microsecond of double
      // resolution for UNIX-time offsets), and never more than half its RTT.
      const Peer::Exchange* best = nullptr;
      for (const Peer::Exchange& e : peer.done)
        if (e.rtt_s <= config.max_rtt_s && (best == nullptr || e.rtt_s < best->rtt_s)) best = &e;
      ASSERT_NE(best, nullptr);
      const double tolerance_s = std::abs(offset_s) > 1e6 ? 5e-7 : 5e-9;
      EXPECT_NEAR(clock.rtt_s(), best->rtt_s, tolerance_s);
      EXPECT_NEAR(clock.offset_s() - offset_s, best->asymmetry_s / 2, tolerance_s) << i;
      EXPECT_LE(std::abs(clock.offset_s() - offset_s), clock.rtt_s() / 2 + tolerance_s);
      EXPECT_NEAR(clock.toLocal_s(now_s - offset_s), now_s, best->rtt_s / 2 + tolerance_s);
    }
    EXPECT_EQ(clock.stats().resets, 0u);
    EXPECT_EQ(clock.stats().replies_used + clock.stats().replies_too_slow, 100u);
    EXPECT_GT(clock.stats().replies_used, 80u);  // P(RTT > 20 ms) is about 3 %
  }
}

TEST(LinkTimesync, RefusesSlowRepliesAndRepliesThatAreNotOurs) {
  TimesyncClock clock({.max_rtt_s = 0.01});
  const auto request = clock.request(100.0);
  ASSERT_TRUE(request.has_value());
  // Another system's request answered on a shared link: a ts1 we never sent.
  EXPECT_FALSE(clock.receive({.tc1_ns = 5, .ts1_ns = request->ts1_ns + 1}, 100.001).has_value());
  EXPECT_EQ(clock.stats().replies_not_ours, 1u);
  // Our request answered 15 ms later: over the bound.
  EXPECT_FALSE(clock.receive({.tc1_ns = 5'000'000'000, .ts1_ns = request->ts1_ns}, 100.015).has_value());
  EXPECT_EQ(clock.stats().replies_too_slow, 1u);
  // The same reply again: used up.
  clock.receive({.tc1_ns = 5'000'000'000, .ts1_ns = request->ts1_ns}, 100.002);
  EXPECT_EQ(clock.stats().replies_not_ours, 2u);
  EXPECT_EQ(clock.stats().replies_used, 0u);
  EXPECT_FALSE(clock.converged());
}

TEST(LinkTimesync, LosesConvergenceWhenRepliesStopAndResetsWhenThePeerReboots) {
  TimesyncConfig config;
  config.min_samples = 3;
  TimesyncClock clock(config);
  const auto reply = [&](double sent_s, double remote_s) {
    const auto request = clock.request(sent_s);
    ASSERT_TRUE(request.has_value());
    clock.receive({.tc1_ns = std::llround(remote_s * 1e9), .ts1_ns = request->ts1_ns}, sent_s + 0.002);
  };
  for (int i = 0; i < 5; ++i) reply(50.0 + 0.1 * i, 10.0 + 0.1 * i + 0.001);  // offset 40 s
  EXPECT_TRUE(clock.converged());
  EXPECT_NEAR(clock.offset_s(), 40.0, 1e-9);
  EXPECT_FALSE(clock.request(53.0).has_value() && clock.converged());  // 2.6 s of silence: all samples aged out
  EXPECT_FALSE(clock.converged());
  // The peer rebooted: its time is 0.5 s, the offset 53.1 s.
  reply(53.5, 0.501);
  EXPECT_EQ(clock.stats().resets, 0u);  // the window was empty: nothing to reset
  EXPECT_NEAR(clock.offset_s(), 53.0, 1e-9);
  for (int i = 1; i < 3; ++i) reply(53.5 + 0.1 * i, 0.501 + 0.1 * i);
  EXPECT_TRUE(clock.converged());
  // A reboot while converged resets the window to the new sample.
  reply(54.0, 0.001);
  EXPECT_EQ(clock.stats().resets, 1u);
  EXPECT_FALSE(clock.converged());
  EXPECT_NEAR(clock.offset_s(), 54.0, 1e-9);
}

}  // namespace
}  // namespace coni::link
