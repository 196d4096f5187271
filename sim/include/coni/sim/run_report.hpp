#pragma once
// What produced a flight and what it measured, as one JSON object: `coni fly --json`, the
// flight log's `# run:` header line, the playback page's header and a sweep's rows all use it,
// so that every report echoes the inputs that produced it (docs/flight-log.md).
#include <limits>
#include <string>

#include "coni/common/json.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

struct RunInputs {
  std::string scheme;          // "fixed-point" or "fixed-plan"
  std::string reference_path;  // fixed plan: the reference file flown; empty otherwise
  std::string reference_name;  // its name header
  Eigen::Vector3d point_N_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // fixed point
  std::string profile;         // the simulator profile; empty: none
  std::string controller_preset;  // the controller preset (--controller); empty: none
  std::string scene_path;      // empty: none
  // The identity of the files flown: FNV-1a 64 of their bytes (common/files.hpp), so that a
  // later `coni playback --ref/--scene` can refuse another file; empty: none.
  std::string reference_fnv1a64, scene_fnv1a64;
  double duration_s = 0.0;     // simulated time asked for
  SimulatorConfig simulator;   // in full, after every override
  onboard::OnboardConfig controller;  // the whole controller config (its YAML's keys)
};

// "inputs": {scheme, reference, point_N_m, motion, v_mps, omega_radps, seed, profile,
// controller_preset, scene, duration_s, simulator: {...}, controller: {...}}; null where a
// value does not apply.
void writeRunInputsJson(JsonWriter& json, const RunInputs& inputs);
// `"controller_model": {...}`: the vehicle the controller models of the `flown` one, its rotor
// drag as the model carries it and its limits (the MPC's input bounds). coni fly's inputs and
// coni onboard's both hold it, so that one reader takes the bounds from either.
void writeControllerModelJson(JsonWriter& json, const onboard::OnboardConfig& controller, const vehicles::VehicleDescription& flown);
// The metric keys of a flight (steps, errors, solver times, status counts, touchdown, faults
// and estimator, each null where it does not apply).
void writeFlightMetricsJson(JsonWriter& json, const FlightMetrics& metrics);
// {"inputs": {...}, metrics...} on one line.
std::string runJson(const RunInputs& inputs, const FlightMetrics& metrics);

}  // namespace coni::sim
