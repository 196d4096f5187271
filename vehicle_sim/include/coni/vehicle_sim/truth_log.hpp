#pragma once
// The vehicle simulator's truth log (docs/vehicle-sim.md): CSV, one row per truth period
// (10 ms), its time on CLOCK_MONOTONIC so that a log of coni onboard on the same machine joins
// it; the flight log's truth columns plus the command applied and the autopilot's state.
#include <string>
#include <vector>

#include "coni/vehicle_sim/vehicle_simulation.hpp"

namespace coni::vehicle_sim {

inline constexpr const char* kTruthLogFormat = "coni-vehicle-sim-truth 1";
const std::vector<std::string>& truthLogColumns();
// '# format: ' kTruthLogFormat, '# run: RUN_JSON' when given, the column row, the rows;
// `start_monotonic_s` is CLOCK_MONOTONIC at simulation time 0.
std::string formatTruthLog(const std::vector<TruthRow>& rows, double start_monotonic_s, const std::string& run_json = "");
// Atomically (temporary file, then rename); InputError naming the path.
void writeTruthLog(const std::string& path, const std::vector<TruthRow>& rows, double start_monotonic_s,
                   const std::string& run_json = "");

}  // namespace coni::vehicle_sim
