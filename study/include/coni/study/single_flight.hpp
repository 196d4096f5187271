#pragma once
// One flight as `coni fly` flies it, from the inputs it takes: coni fly and the Python module
// both resolve and fly through here, so that the same inputs give the same flight bit for bit.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/reference.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/sim/run_report.hpp"

namespace coni::study {

struct FlightRequest {
  // Exactly one of: a reference file (the fixed plan, read once: a pipe works), a reference
  // already in memory (the fixed plan; `reference_label` names it in errors, its run line has
  // no path), or a point of N to hold (the fixed point, level, yaw 0).
  std::optional<std::string> reference_path;
  std::optional<Reference> reference;
  std::string reference_label = "reference";
  std::optional<Eigen::Vector3d> point_N_m;
  std::optional<std::string> motion;      // replaces the simulator config's motion.type
  std::optional<double> duration_s;       // default: the scheme's (sim::FlightRules)
  std::optional<std::string> scene_path;  // the scene the flight may collide with
  bool force = false;                     // fly a reference or thrust bound that fails the checks
  bool keep_log = true;
  sim::SimulatorChoice simulator;
  std::vector<ConfigOverride> set;  // every --set, in order: "controller." keys are the controller's
  std::optional<std::string> controller_preset, controller_config;
};

// The request resolved: every config after its overrides, ready to fly.
struct PlannedFlight {
  sim::SimulatorConfig simulator;
  onboard::OnboardConfig controller;
  sim::RunInputs inputs;        // what the run line records
  sim::FlightOptions options;   // options.scene points into `scene`
  double lap_period_s = 0.0;    // a periodic reference's lap, for the ring passes
  Reference reference;          // the reference flown (no samples for a point), for the page
  std::unique_ptr<geometry::Scene> scene;  // null: none
  std::unique_ptr<mpc::ReferenceWindow> window;
};

// Resolves a request as coni fly does, in its order: the simulator config (profile, file,
// --set, shorthands), the motion, the motion keys read, the controller config, the thrust
// check, the reference and its check against the controller's limits (unless `force`), the
// scene. Throws InputError for every fault in them (coni fly's messages).
PlannedFlight planFlight(const FlightRequest& request);
// Flies it (sim::fly).
sim::FlightResult flyPlanned(const PlannedFlight& plan);

// Throws InputError ("SOURCE: fails coni check ...; --force flies it anyway") when the reference
// breaks the controller's thrust, rate, speed or acceleration limits or its columns disagree.
void requireReferenceWithinLimits(const Reference& reference, const std::string& source, const mpc::ControllerConfig& controller);

}  // namespace coni::study
