#pragma once
// Fault injection (docs/simulator.md#faults): faults a real flight has, each active in time
// windows, so that a test can show the controller survives it and recovers after it ends.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"

namespace coni::sim {

// When a fault is active: off while duration_s is 0. With rate_per_s 0, once, over
// [start_s, start_s + duration_s); with rate_per_s > 0, windows of duration_s that start as a
// Poisson process of that rate from start_s on (seeded).
struct FaultWindow {
  double start_s = 0.0;
  double duration_s = 0.0;  // 0 = off
  double rate_per_s = 0.0;
  void visitWindow(ConfigVisitor& v);  // the three fields with their ranges
  bool enabled() const { return duration_s > 0.0; }
};

struct EstimateDropoutFault : FaultWindow {  // no relative estimate arrives
  void visit(ConfigVisitor& v) { visitWindow(v); }
};
struct EstimateNanFault : FaultWindow {  // every estimate that arrives is NaN
  void visit(ConfigVisitor& v) { visitWindow(v); }
};
struct EstimateOutlierFault : FaultWindow {  // every estimate is off by magnitude_m in a random direction
  double magnitude_m = 1.0;
  void visit(ConfigVisitor& v);
};
struct ImuDropoutFault : FaultWindow {  // the target IMU delivers no sample (the filter holds)
  void visit(ConfigVisitor& v) { visitWindow(v); }
};
struct ImuOutlierFault : FaultWindow {  // every IMU sample carries a spike in a random direction
  double accel_mps2 = 20.0;
  double gyro_radps = 2.0;
  void visit(ConfigVisitor& v);
};
struct LatencyStepFault : FaultWindow {  // the estimate's latency grows by extra_latency_s
  double extra_latency_s = 0.1;
  void visit(ConfigVisitor& v);
};
struct RotorLossFault : FaultWindow {  // one rotor loses a fraction of its thrust
  int rotor = 0;                       // 0..3
  double fraction = 0.3;
  void visit(ConfigVisitor& v);
};

struct FaultsConfig {
  EstimateDropoutFault estimate_dropout;
  EstimateNanFault estimate_nan;
  EstimateOutlierFault estimate_outlier;
  ImuDropoutFault imu_dropout;
  ImuOutlierFault imu_outlier;
  LatencyStepFault latency_step;
  RotorLossFault rotor_loss;
  void visit(ConfigVisitor& v);  // every window's range: validateConfig() checks them
  // Throws InputError naming the fault's start_s (relative to this section: "estimate_nan.start_s")
  // when a fault on opens at or after a flight of `duration_s` ends: it would never act, yet be
  // counted (docs/simulator.md).
  void validateWithin(double duration_s) const;
};

// Bits of FaultSchedule::activeMask(), in the flight log's `faults` column.
enum FaultBit : unsigned {
  kFaultEstimateDropout = 1u << 0,
  kFaultEstimateNan = 1u << 1,
  kFaultEstimateOutlier = 1u << 2,
  kFaultImuDropout = 1u << 3,
  kFaultImuOutlier = 1u << 4,
  kFaultLatencyStep = 1u << 5,
  kFaultRotorLoss = 1u << 6,
};
const char* faultName(unsigned bit);  // "estimate_dropout", ...

// Every fault's windows over [0, horizon_s], drawn once from the seed (each fault its own stream);
// a window is clipped at horizon_s (the flight's end), and one that would open there or later
// is refused (FaultsConfig::validateWithin).
class FaultSchedule {
 public:
  FaultSchedule() = default;
  FaultSchedule(const FaultsConfig& config, double horizon_s, std::uint64_t seed);
  unsigned activeMask(double t_s) const;
  bool active(unsigned bit, double t_s) const { return (activeMask(t_s) & bit) != 0; }
  bool any() const { return !windows_.empty(); }
  double firstStart_s() const;  // +inf with no fault
  double lastEnd_s() const;     // -inf with no fault
  const FaultsConfig& config() const { return config_; }

 private:
  struct Window {
    unsigned bit;
    double begin_s, end_s;
  };
  FaultsConfig config_;
  std::vector<Window> windows_;
  double longest_s_ = 0.0;
};

}  // namespace coni::sim
