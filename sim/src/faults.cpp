#include "coni/sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "coni/common/random.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::sim {

void FaultWindow::visitWindow(ConfigVisitor& v) {
  v.field("start_s", start_s, "the (first) window opens at this time", Range::closed(0.0, 3600.0));
  v.field("duration_s", duration_s, "each window's length; 0 = off", Range::closed(0.0, 3600.0));
  v.field("rate_per_s", rate_per_s, "0: one window; > 0: windows open as a Poisson process of this rate from start_s",
          Range::closed(0.0, 10.0));
}

void EstimateOutlierFault::visit(ConfigVisitor& v) {
  visitWindow(v);
  v.field("magnitude_m", magnitude_m, "each estimate's position is this far off, in a random direction",
          Range::closed(0.0, 100.0));
}

void ImuOutlierFault::visit(ConfigVisitor& v) {
  visitWindow(v);
  v.field("accel_mps2", accel_mps2, "spike on the specific force, random direction", Range::closed(0.0, 1000.0));
  v.field("gyro_radps", gyro_radps, "spike on the gyro, random direction", Range::closed(0.0, 100.0));
}

void LatencyStepFault::visit(ConfigVisitor& v) {
  visitWindow(v);
  v.field("extra_latency_s", extra_latency_s, "added to the estimate's latency", Range::closed(0.0, 1.0));
}

void RotorLossFault::visit(ConfigVisitor& v) {
  visitWindow(v);
  v.field("rotor", rotor, "which rotor", Range::closed(0, 3));
  v.field("fraction", fraction, "the fraction of its thrust lost", Range::closed(0.0, 1.0));
}

void FaultsConfig::visit(ConfigVisitor& v) {
  v.section("estimate_dropout", estimate_dropout, "no relative estimate arrives");
  v.section("estimate_nan", estimate_nan, "the estimates that arrive are NaN");
  v.section("estimate_outlier", estimate_outlier, "the estimates are off by a fixed distance");
  v.section("imu_dropout", imu_dropout, "the target IMU delivers nothing");
  v.section("imu_outlier", imu_outlier, "the target IMU's samples carry spikes");
  v.section("latency_step", latency_step, "the estimate's latency steps up");
  v.section("rotor_loss", rotor_loss, "one rotor loses part of its thrust (rate-loop mode)");
}

void FaultsConfig::validateWithin(double duration_s) const {
  const std::initializer_list<const FaultWindow*> windows = {&estimate_dropout, &estimate_nan, &estimate_outlier, &imu_dropout,
                                                             &imu_outlier,      &latency_step, &rotor_loss};
  for (const FaultWindow* window : windows)
    if (window->enabled() && !(window->start_s < duration_s))
      requireField(false, fieldPath(*this, window->start_s),  // relative to faults: the caller says where they were given
                   "before the flight's end at " + formatNumber(duration_s) + " s (a window from there on never acts)",
                   window->start_s);
}

const char* faultName(unsigned bit) {
  switch (bit) {
    case kFaultEstimateDropout: return "estimate_dropout";
    case kFaultEstimateNan: return "estimate_nan";
    case kFaultEstimateOutlier: return "estimate_outlier";
    case kFaultImuDropout: return "imu_dropout";
    case kFaultImuOutlier: return "imu_outlier";
    case kFaultLatencyStep: return "latency_step";
    case kFaultRotorLoss: return "rotor_loss";
  }
  return "unknown";
}

FaultSchedule::FaultSchedule(const FaultsConfig& config, double horizon_s, std::uint64_t seed) : config_(config) {
  validateConfig(config_);
  config_.validateWithin(horizon_s);
  const std::pair<unsigned, const FaultWindow*> faults[] = {
      {kFaultEstimateDropout, &config_.estimate_dropout}, {kFaultEstimateNan, &config_.estimate_nan},
      {kFaultEstimateOutlier, &config_.estimate_outlier}, {kFaultImuDropout, &config_.imu_dropout},
      {kFaultImuOutlier, &config_.imu_outlier},           {kFaultLatencyStep, &config_.latency_step},
      {kFaultRotorLoss, &config_.rotor_loss}};
  // One stream id per fault is reserved: a fault added here needs kFaultCount raised.
  static_assert(std::extent_v<decltype(faults)> == seed_streams::kFaultCount);
  int index = 0;
  for (const auto& [bit, window] : faults) {
    RandomStream random(deriveSeed(seed, seed_streams::kFaultsFirst + index++));  // each fault its own stream
    if (!window->enabled()) continue;
    if (window->rate_per_s == 0.0) {
      windows_.push_back({bit, window->start_s, std::min(window->start_s + window->duration_s, horizon_s)});
      longest_s_ = std::max(longest_s_, window->duration_s);
      continue;
    }
    longest_s_ = std::max(longest_s_, window->duration_s);
    // Poisson arrivals: exponential gaps. At most 10 per second over at most 3600 s.
    for (double t = window->start_s;;) {
      t += -std::log(1.0 - random.uniform(0.0, 1.0)) / window->rate_per_s;
      if (t > horizon_s) break;
      windows_.push_back({bit, t, std::min(t + window->duration_s, horizon_s)});
    }
  }
  std::sort(windows_.begin(), windows_.end(), [](const Window& a, const Window& b) { return a.begin_s < b.begin_s; });
}

unsigned FaultSchedule::activeMask(double t_s) const {
  // Windows sorted by their start; every one of a fault lasts the same, so the fault is active
  // iff its latest window opened by t has not closed. Scan back from the last one opened.
  const auto end = std::upper_bound(windows_.begin(), windows_.end(), t_s,
                                    [](double t, const Window& w) { return t < w.begin_s; });
  unsigned mask = 0, seen = 0;
  for (auto it = end; it != windows_.begin();) {
    --it;
    if (t_s - it->begin_s >= longest_s_) break;  // no earlier window can still be open
    if (seen & it->bit) continue;
    seen |= it->bit;
    if (t_s < it->end_s) mask |= it->bit;
  }
  return mask;
}

double FaultSchedule::firstStart_s() const {
  return windows_.empty() ? std::numeric_limits<double>::infinity() : windows_.front().begin_s;
}

double FaultSchedule::lastEnd_s() const {
  double last = -std::numeric_limits<double>::infinity();
  for (const Window& w : windows_) last = std::max(last, w.end_s);
  return last;
}

}  // namespace coni::sim
