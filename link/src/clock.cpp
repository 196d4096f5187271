#include "coni/link/clock.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "coni/common/error.hpp"

namespace coni::link {
namespace {

std::int64_t nanosecondsOf(double seconds) { return std::llround(seconds * 1e9); }

}  // namespace

double monotonicNow_s() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

void TimesyncConfig::visit(ConfigVisitor& v) {
  v.field("request_period_s", request_period_s, "time between our TIMESYNC requests (s)", Range::above(0.0));
  v.field("max_rtt_s", max_rtt_s, "replies with a longer round trip are not used (s)", Range::above(0.0));
  v.field("window_s", window_s, "the estimate is the smallest-RTT sample of this last stretch (s)", Range::above(0.0));
  v.field("min_samples", min_samples, "samples in the window before the clock counts as converged (at most the samples it holds)",
          Range::closed(1, TimesyncClock::kMaxSamples));
  v.field("reset_offset_s", reset_offset_s, "a sample this far (plus half its RTT) from the estimate resets it (s)",
          Range::above(0.0));
}

TimesyncClock::TimesyncClock(const TimesyncConfig& config) : config_(config) { validateConfig(config_); }

void TimesyncClock::prune(double now_s) {
  while (count_ > 0 && samples_[first_].at_s < now_s - config_.window_s) {
    first_ = (first_ + 1) % kMaxSamples;
    --count_;
  }
  choose();
}

void TimesyncClock::choose() {
  if (count_ == 0) return;  // the last estimate stands, not converged
  const Sample* best = nullptr;
  for (int i = 0; i < count_; ++i) {
    const Sample& sample = samples_[(first_ + i) % kMaxSamples];
    if (best == nullptr || sample.rtt_s < best->rtt_s) best = &sample;
  }
  best_offset_s_ = best->offset_s;
  best_rtt_s_ = best->rtt_s;
}

std::optional<mavlink::Timesync> TimesyncClock::request(double now_s, std::uint8_t target_system,
                                                        std::uint8_t target_component) {
  prune(now_s);
  // 1 us of slack: a caller stepping by the period in floating point gets every request.
  if (last_request_s_ && now_s - *last_request_s_ < config_.request_period_s - 1e-6) return std::nullopt;
  last_request_s_ = now_s;
  const std::int64_t now_ns = nanosecondsOf(now_s);
  outstanding_ns_[next_outstanding_] = now_ns;
  next_outstanding_ = (next_outstanding_ + 1) % kOutstanding;
  ++stats_.requests_sent;
  return mavlink::Timesync{.tc1_ns = 0, .ts1_ns = now_ns, .target_system = target_system, .target_component = target_component};
}

std::optional<mavlink::Timesync> TimesyncClock::receive(const mavlink::Timesync& message, double now_s,
                                                        std::uint8_t from_system, std::uint8_t from_component) {
  const std::int64_t now_ns = nanosecondsOf(now_s);
  if (message.tc1_ns == 0) {
    ++stats_.requests_answered;
    return mavlink::Timesync{.tc1_ns = now_ns, .ts1_ns = message.ts1_ns, .target_system = from_system,
                             .target_component = from_component};
  }
  prune(now_s);
  // A reply: to one of our outstanding requests (else another's request answered on a shared
  // link, or one we already used), each used once.
  std::int64_t* sent = nullptr;
  for (std::int64_t& outstanding : outstanding_ns_)
    if (outstanding != 0 && outstanding == message.ts1_ns) sent = &outstanding;
  if (sent == nullptr || now_ns < message.ts1_ns) {
    ++stats_.replies_not_ours;
    return std::nullopt;
  }
  *sent = 0;
  const double rtt_s = 1e-9 * static_cast<double>(now_ns - message.ts1_ns);
  if (rtt_s > config_.max_rtt_s) {
    ++stats_.replies_too_slow;
    return std::nullopt;
  }
  // The midpoint without overflow (a peer in UNIX time has stamps near 1.8e18 ns).
  const std::int64_t midpoint_ns = message.ts1_ns + (now_ns - message.ts1_ns) / 2;
  const double offset_s = 1e-9 * static_cast<double>(midpoint_ns - message.tc1_ns);
  if (count_ > 0 && std::abs(offset_s - best_offset_s_) > config_.reset_offset_s + rtt_s / 2) {
    count_ = 0;
    ++stats_.resets;
  }
  if (count_ == kMaxSamples) {
    first_ = (first_ + 1) % kMaxSamples;
    --count_;
  }
  samples_[(first_ + count_) % kMaxSamples] = {now_s, rtt_s, offset_s};
  ++count_;
  ++stats_.replies_used;
  choose();
  return std::nullopt;
}

void ArrivalClockConfig::visit(ConfigVisitor& v) {
  v.field("window_s", window_s, "the offset is the smallest (arrival - stamp) of this last stretch of arrivals (s)",
          Range::above(0.0));
  v.field("jump_s", jump_s, "a stamp this far ahead of the estimate, or back of the last stamp, resets it (s)", Range::above(0.0));
  v.field("min_samples", min_samples, "samples since the last reset before the estimate counts as valid", Range::atLeast(1));
}

ArrivalClock::ArrivalClock(const ArrivalClockConfig& config) : config_(config) {
  validateConfig(config_);
  bucket_s_ = config_.window_s / kBuckets;
  reset();
}

void ArrivalClock::reset() {
  for (Bucket& bucket : buckets_) bucket = {std::numeric_limits<std::int64_t>::min(), 0.0};
  samples_ = 0;
}

void ArrivalClock::observe(double stamp_s, double arrival_s) {
  const double difference_s = arrival_s - stamp_s;
  if (samples_ > 0 && (difference_s < offset_s_ - config_.jump_s || stamp_s < last_stamp_s_ - config_.jump_s)) {
    reset();
    ++resets_;
  }
  last_stamp_s_ = stamp_s;
  const auto index = static_cast<std::int64_t>(std::floor(arrival_s / bucket_s_));
  Bucket& bucket = buckets_[((index % kBuckets) + kBuckets) % kBuckets];
  if (bucket.index != index) {
    bucket = {index, difference_s};
  } else {
    bucket.min_difference_s = std::min(bucket.min_difference_s, difference_s);
  }
  double envelope_s = difference_s;
  for (const Bucket& b : buckets_)
    if (b.index > index - kBuckets && b.index <= index) envelope_s = std::min(envelope_s, b.min_difference_s);
  offset_s_ = envelope_s;
  ++samples_;
}

}  // namespace coni::link
