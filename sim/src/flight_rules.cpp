#include "coni/sim/flight_rules.hpp"

#include "coni/common/error.hpp"

namespace coni::sim {

FlightRules fixedPointRules() { return {}; }

FlightRules fixedPlanRules(const Reference& reference) {
  FlightRules rules;
  rules.duration_s = reference.periodic ? 3.0 * reference.duration_s : reference.duration_s + 5.0;
  rules.stop_at_touchdown = !reference.periodic && reference.samples.back().p_N_m.norm() < 0.05;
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
