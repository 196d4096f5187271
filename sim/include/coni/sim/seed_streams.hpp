#pragma once
// Every stream id passed to deriveSeed(seed, id), in one place, so that a new noise source
// takes a free id and no two sources ever share draws. The ids are part of every flight's
// bits: changing one changes the flights that draw from it (docs/simulator.md).
//
// Two levels. The flight seed (SimulatorConfig::seed) gives each component its own seed
// (ids 1-7); each component derives its draws from that seed (ids 100 * its level-one id
// + n, so the hundreds say whose it is). A fault's stream is kFaultsFirst + the fault's
// index in FaultSchedule's table, one id per fault.
#include <cstddef>
#include <cstdint>
#include <iterator>

namespace coni::sim::seed_streams {

// From the flight seed: each component's seed.
inline constexpr std::uint64_t kTargetMotion = 1;      // TargetMotion: the random motion's sinusoids
inline constexpr std::uint64_t kTargetImu = 2;         // TargetImu: the vehicle IMU's noise
inline constexpr std::uint64_t kRelativeEstimate = 3;  // SimulatedLocalisation: the estimate's noise
inline constexpr std::uint64_t kWindGusts = 4;         // the wind gusts' Gauss-Markov process
inline constexpr std::uint64_t kComputationDelay = 5;  // the controller's computation time, each step
inline constexpr std::uint64_t kQuadrotor = 6;         // Quadrotor: its rate gyro's noise
inline constexpr std::uint64_t kFaults = 7;            // FaultSchedule: the faults' windows
inline constexpr std::uint64_t kVehicleSimInjections = 8;  // coni vehicle-sim's injected garbage (vehicle_sim/runner.hpp)

// From TargetMotion's seed.
inline constexpr std::uint64_t kMotionSinusoids = 101;  // the random motion's weights, frequencies, phases

// From TargetImu's seed.
inline constexpr std::uint64_t kImuAccelNoise = 201;       // white noise on the specific force
inline constexpr std::uint64_t kImuGyroNoise = 202;        // white noise on the body rate
inline constexpr std::uint64_t kImuVibrationPhases = 203;  // the vibration's phases, drawn once
inline constexpr std::uint64_t kImuOutliers = 204;         // the outlier fault's spike directions

// From SimulatedLocalisation's seed.
inline constexpr std::uint64_t kEstimatePositionNoise = 301;    // white noise on p
inline constexpr std::uint64_t kEstimateVelocityNoise = 302;    // white noise on v
inline constexpr std::uint64_t kEstimateAttitudeNoise = 303;    // white noise on q
inline constexpr std::uint64_t kEstimateCorrelatedNoise = 304;  // the correlated (random-walk) error's drive
inline constexpr std::uint64_t kEstimateOutliers = 305;         // whether a sample is an outlier, and its direction
inline constexpr std::uint64_t kEstimateDropouts = 306;         // whether a sample is dropped
inline constexpr std::uint64_t kEstimateFaultOutliers = 307;    // the estimate_outlier fault's directions

// From Quadrotor's seed.
inline constexpr std::uint64_t kQuadrotorGyroNoise = 601;  // white noise on the measured body rate

// From FaultSchedule's seed: kFaultsFirst + i for the i-th fault (kFaultCount of them).
inline constexpr std::uint64_t kFaultsFirst = 701;
inline constexpr std::uint64_t kFaultCount = 7;  // FaultSchedule's table: estimate_dropout .. rotor_loss

// From tests/estimation_harness.hpp's own seed (test code only): its localisation noise.
inline constexpr std::uint64_t kHarnessPositionNoise = 9101;
inline constexpr std::uint64_t kHarnessVelocityNoise = 9102;
inline constexpr std::uint64_t kHarnessAttitudeNoise = 9103;
inline constexpr std::uint64_t kHarnessCorrelatedNoise = 9104;

// Every id above as a range [first, first + count), for the collision check.
struct StreamRange {
  std::uint64_t first;
  std::uint64_t count;
};
inline constexpr StreamRange kAllStreams[] = {
    {kTargetMotion, 1},          {kTargetImu, 1},
    {kRelativeEstimate, 1},      {kWindGusts, 1},
    {kComputationDelay, 1},      {kQuadrotor, 1},
    {kFaults, 1},                {kVehicleSimInjections, 1},
    {kMotionSinusoids, 1},
    {kImuAccelNoise, 1},         {kImuGyroNoise, 1},
    {kImuVibrationPhases, 1},    {kImuOutliers, 1},
    {kEstimatePositionNoise, 1}, {kEstimateVelocityNoise, 1},
    {kEstimateAttitudeNoise, 1}, {kEstimateCorrelatedNoise, 1},
    {kEstimateOutliers, 1},      {kEstimateDropouts, 1},
    {kEstimateFaultOutliers, 1}, {kQuadrotorGyroNoise, 1},
    {kFaultsFirst, kFaultCount}, {kHarnessPositionNoise, 1},
    {kHarnessVelocityNoise, 1},  {kHarnessAttitudeNoise, 1},
    {kHarnessCorrelatedNoise, 1},
};

// True when no two ranges share an id. Ids differ even across levels (a component's seed
// differs from the flight seed anyway), so that an id names one draw wherever it is read.
constexpr bool disjoint(const StreamRange* ranges, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t j = i + 1; j < count; ++j)
      if (ranges[i].first < ranges[j].first + ranges[j].count && ranges[j].first < ranges[i].first + ranges[i].count)
        return false;
  return true;
}
static_assert(disjoint(kAllStreams, std::size(kAllStreams)), "two seed streams share an id");
// The check itself catches a range that covers another's id.
inline constexpr StreamRange kOverlappingForCheck[] = {{kFaultsFirst, kFaultCount}, {kFaultsFirst + kFaultCount - 1, 1}};
static_assert(!disjoint(kOverlappingForCheck, std::size(kOverlappingForCheck)));

}  // namespace coni::sim::seed_streams
