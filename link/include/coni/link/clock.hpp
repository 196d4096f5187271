#pragma once
// Time (docs/link.md): the local monotonic clock, and two estimators that map a remote stamp
// onto it, local = remote + offset. Both are plain and deterministic: every time is passed in
// (so tests inject it), nothing allocates after construction, nothing throws but the constructors' check of
// their config (validateConfig: InputError naming the field and value).
#include <cstdint>
#include <optional>

#include "coni/common/config.hpp"
#include "coni/mavlink/messages.hpp"

namespace coni::link {

// CLOCK_MONOTONIC in seconds: never steps, counts from an arbitrary origin (the boot).
double monotonicNow_s();

struct TimesyncConfig {
  double request_period_s = 0.1;
  double max_rtt_s = 0.02;
  double window_s = 2.0;
  int min_samples = 5;
  double reset_offset_s = 0.05;
  void visit(ConfigVisitor& v);  // the fields with their ranges (validateConfig checks them)
};

struct TimesyncStats {
  std::uint64_t requests_sent = 0;
  std::uint64_t replies_used = 0;
  std::uint64_t replies_too_slow = 0;     // RTT above max_rtt_s
  std::uint64_t replies_not_ours = 0;     // ts1 is none of our outstanding requests
  std::uint64_t requests_answered = 0;    // the peer's requests
  std::uint64_t resets = 0;               // the offset jumped (the peer rebooted, its clock stepped)
};

// MAVLink's TIMESYNC (message 111) with a peer that answers, as PX4 does. Our request carries
// tc1 = 0 and ts1 = our monotonic time in ns; the reply carries tc1 = the peer's time in ns
// (PX4: since its boot) and ts1 ours echoed. A reply received at now gives
//   rtt = now - ts1,   offset = (ts1 + now) / 2 - tc1,
// the peer's stamp taken at the midpoint of the round trip; its error is half the asymmetry of
// the two delays, at most rtt / 2. The estimate is the sample of the smallest RTT among those of
// the last window_s (least room for asymmetry; a median would follow the load's asymmetric
// queueing); a sample whose offset leaves the estimate by more than reset_offset_s + its
// rtt / 2 resets the window.
class TimesyncClock {
 public:
  static constexpr int kMaxSamples = 64;     // samples in the window at most (the oldest go first)
  static constexpr int kOutstanding = 16;    // our requests whose replies are still accepted

  explicit TimesyncClock(const TimesyncConfig& config = {});

  // Our request to send now, or nothing when the last was sent less than request_period_s
  // ago. Also forgets samples older than window_s, so that silence loses convergence.
  std::optional<mavlink::Timesync> request(double now_s, std::uint8_t target_system = 0, std::uint8_t target_component = 0);
  // A TIMESYNC received at now_s from (system, component): a request of the peer's gives the
  // answer to send back (tc1 = our now, ts1 = theirs); a reply to one of ours updates the
  // estimate and gives nothing.
  std::optional<mavlink::Timesync> receive(const mavlink::Timesync& message, double now_s, std::uint8_t from_system = 0,
                                           std::uint8_t from_component = 0);

  bool converged() const { return count_ >= config_.min_samples; }
  double offset_s() const { return best_offset_s_; }  // local = remote + offset; 0 until a sample
  double rtt_s() const { return best_rtt_s_; }        // of the sample the estimate comes from
  double toLocal_s(double remote_s) const { return remote_s + best_offset_s_; }
  const TimesyncStats& stats() const { return stats_; }

 private:
  struct Sample {
    double at_s, rtt_s, offset_s;
  };
  void prune(double now_s);
  void choose();

  TimesyncConfig config_;
  std::int64_t outstanding_ns_[kOutstanding] = {};
  int next_outstanding_ = 0;
  std::optional<double> last_request_s_;
  Sample samples_[kMaxSamples] = {};
  int first_ = 0;  // ring: the oldest sample
  int count_ = 0;
  double best_offset_s_ = 0.0;
  double best_rtt_s_ = 0.0;
  TimesyncStats stats_;
};

struct ArrivalClockConfig {
  double window_s = 2.0;
  double jump_s = 0.5;
  int min_samples = 10;
  void visit(ConfigVisitor& v);  // the fields with their ranges (validateConfig checks them)
};

// For a source that does not answer TIMESYNC (the target's IMU, the localisation system): the
// offset from arrival times alone. Latency is never negative, so over a window the smallest
// (arrival - stamp) is the offset plus the smallest latency in it: the estimate is that lower
// envelope, over the last window_s of arrivals (kept as kBuckets minima of window_s / kBuckets
// each, so the window is between (kBuckets - 1) / kBuckets window_s and window_s long). Stamps
// in the source's boot time or in UNIX time both work (as doubles, UNIX seconds resolve to a
// quarter microsecond). toLocal_s(stamp) is late by the window's smallest latency: a latency
// computed from it is short by that much. A stamp that runs ahead of the estimate by more than
// jump_s (a clock stepped forward), or back of the previous stamp by more than jump_s (a
// reboot, a step back), resets the estimate to that sample alone; a late arrival never does.
class ArrivalClock {
 public:
  static constexpr int kBuckets = 16;

  explicit ArrivalClock(const ArrivalClockConfig& config = {});

  void observe(double stamp_s, double arrival_s);

  bool valid() const { return samples_ >= static_cast<std::uint64_t>(config_.min_samples); }  // since the last reset
  double offset_s() const { return offset_s_; }  // local = stamp + offset; 0 before any sample
  double toLocal_s(double stamp_s) const { return stamp_s + offset_s_; }
  std::uint64_t resets() const { return resets_; }
  std::uint64_t samplesSinceReset() const { return samples_; }

 private:
  struct Bucket {
    std::int64_t index;
    double min_difference_s;
  };
  void reset();

  ArrivalClockConfig config_;
  double bucket_s_;
  Bucket buckets_[kBuckets];
  std::uint64_t samples_ = 0;
  std::uint64_t resets_ = 0;
  double last_stamp_s_ = 0.0;
  double offset_s_ = 0.0;
};

}  // namespace coni::link
