#include "coni/sim/flight_rules.hpp"

#include "coni/common/error.hpp"

namespace coni::sim {
namespace {

// A periodic plan flies three laps: the first carries the start's transient, the later ones
// show the steady tracking.
constexpr double kPeriodicPlanLaps = 3.0;
// A plan that is not periodic is flown this long past its end: time to settle on its last
// point, or to touch down, before the flight is judged.
constexpr double kAfterPlanEnd_s = 5.0;
// A plan ending this close to N's origin (the pad's centre) ends on the pad: a landing.
constexpr double kLandingEndRadius_m = 0.05;

}  // namespace

FlightRules fixedPointRules() { return {}; }

FlightRules fixedPlanRules(const Reference& reference) {
  FlightRules rules;
  rules.duration_s = reference.periodic ? kPeriodicPlanLaps * reference.duration_s : reference.duration_s + kAfterPlanEnd_s;
  rules.stop_at_touchdown = !reference.periodic && reference.samples.back().p_N_m.norm() < kLandingEndRadius_m;
  rules.lap_period_s = reference.periodic ? reference.duration_s : 0.0;
  return rules;
}

void requireThrustTheVehicleGives(const SimulatorConfig& simulator, const onboard::OnboardConfig& controller) {
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(controller, simulator.vehicle);
  const double bound = onboard::mpcOnVehicle(controller, modelled).thrust_max_mps2;
  const double vehicle_thrust = simulator.vehicle.maxThrust_mps2();
  if (bound > vehicle_thrust + 1e-12)
    throw InputError("controller.model.vehicle: '" + modelled.name + "' bounds the thrust at " + formatNumber(bound) +
                     " m/s^2, more than the flown vehicle '" + simulator.vehicle.name + "' gives (thrust_to_weight x g = " +
                     formatNumber(vehicle_thrust) + " m/s^2)");
}

}  // namespace coni::sim
