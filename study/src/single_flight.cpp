#include "coni/study/single_flight.hpp"

#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/trajectories/check.hpp"

namespace coni::study {

void requireReferenceWithinLimits(const Reference& reference, const std::string& source, const mpc::ControllerConfig& c) {
  trajectories::CheckLimits limits;
  limits.max_speed_mps = reference.max_speed_mps;
  limits.max_accel_mps2 = reference.max_accel_mps2;
  limits.thrust_min_mps2 = c.thrust_min_mps2;
  limits.thrust_max_mps2 = c.thrust_max_mps2;
  limits.max_rate_xy_radps = c.rate_max_xy_radps;
  limits.max_rate_z_radps = c.rate_max_z_radps;
  const trajectories::CheckReport report = trajectories::checkReference(reference, limits);
  if (report.feasible()) return;
  char line[300];
  if (report.violations.empty()) {  // its columns disagree (check's consistency tests)
    const trajectories::Inconsistency& bad = *report.inconsistency;
    std::snprintf(line, sizeof line, "%s: fails coni check: its %s columns disagree at t = %.3f s; --force flies it anyway", source.c_str(),
                  bad.what.c_str(), bad.time_s);
    throw InputError(line);
  }
  const trajectories::Violation& v = report.violations.front();
  std::snprintf(line, sizeof line, "%s: fails coni check against the controller's limits: %s %.4g at t = %.3f s beyond %.4g; --force flies it anyway",
                source.c_str(), v.limit.c_str(), v.value, v.time_s, v.bound);
  throw InputError(line);
}

PlannedFlight planFlight(const FlightRequest& request) {
  const int schemes = int(request.reference_path.has_value()) + int(request.reference.has_value()) + int(request.point_N_m.has_value());
  if (schemes != 1) throw InputError("give exactly one of --ref REF.csv and --point X,Y,Z");
  PlannedFlight plan;
  std::vector<ConfigOverride> simulator_set = request.set;
  const std::vector<ConfigOverride> controller_overrides = sim::takeControllerOverrides(simulator_set);
  plan.simulator = sim::loadSimulatorChoice(request.simulator, simulator_set);
  if (request.motion) {
    plan.simulator.motion.type = *request.motion;
    validateConfig(plan.simulator);
  }
  sim::requireMotionReads(plan.simulator.motion.type, sim::simulatorChoiceOverrides(request.simulator, simulator_set));
  plan.controller = onboard::loadOnboardConfig(request.controller_preset.value_or(""), request.controller_config.value_or(""),
                                               controller_overrides);
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(plan.controller, plan.simulator.vehicle);
  const mpc::ControllerConfig controller_config = onboard::mpcOnVehicle(plan.controller, modelled);
  if (!request.force) {
    try {
      sim::requireThrustTheVehicleGives(plan.simulator, plan.controller);
    } catch (const InputError& error) {
      throw InputError(std::string(error.what()) + "; --force flies it anyway");
    }
  }

  sim::FlightRules rules;
  sim::RunInputs& inputs = plan.inputs;
  if (request.point_N_m) {
    const Eigen::Vector3d& p = *request.point_N_m;
    for (int i = 0; i < 3; ++i)  // the bound of coni fly's --point
      if (!std::isfinite(p(i)) || std::abs(p(i)) > 100.0)
        throw InputError("point: each coordinate must be within +-100 m, got " + formatNumber(p(i)));
    inputs.scheme = "fixed-point";
    inputs.point_N_m = p;
    plan.window = std::make_unique<mpc::FixedPointWindow>(inputs.point_N_m);
    rules = sim::fixedPointRules();
  } else {
    inputs.scheme = "fixed-plan";
    Reference reference;
    std::string source = request.reference_label;
    if (request.reference_path) {
      inputs.reference_path = source = *request.reference_path;
      const std::string text = readInputFile(inputs.reference_path, kMaxCsvBytes);  // once: a pipe works
      inputs.reference_fnv1a64 = fnv1a64Hex(text);
      reference = parseReference(text, inputs.reference_path);
    } else {
      reference = *request.reference;
    }
    inputs.reference_name = reference.name;
    if (!request.force) requireReferenceWithinLimits(reference, source, controller_config);
    rules = sim::fixedPlanRules(reference);
    plan.reference = reference;  // for the page
    plan.window = std::make_unique<mpc::FixedPlanWindow>(std::move(reference));
  }
  plan.options.stop_at_touchdown = rules.stop_at_touchdown;
  plan.lap_period_s = rules.lap_period_s;
  plan.options.duration_s = request.duration_s.value_or(rules.duration_s);
  if (request.scene_path) {
    const std::string text = readInputFile(*request.scene_path, kMaxYamlBytes);
    inputs.scene_fnv1a64 = fnv1a64Hex(text);
    plan.scene = std::make_unique<geometry::Scene>(geometry::parseScene(text, *request.scene_path));
    plan.options.scene = plan.scene.get();
  }
  plan.options.keep_log = request.keep_log;
  inputs.scene_path = request.scene_path.value_or("");
  inputs.duration_s = plan.options.duration_s;
  inputs.profile = request.simulator.profile.value_or(sim::kDefaultSimulatorProfile);
  inputs.simulator = plan.simulator;
  inputs.controller_preset = request.controller_preset.value_or(onboard::kDefaultControllerPreset);
  inputs.controller = plan.controller;
  return plan;
}

sim::FlightResult flyPlanned(const PlannedFlight& plan) { return sim::fly(plan.simulator, plan.controller, *plan.window, plan.options); }

}  // namespace coni::study
