#pragma once
// What a flight of each scheme flies when not told otherwise, one definition for coni fly, the
// sweeps and the paper table: its length and whether it must land; and the check that the
// controller asks no more thrust than the flown vehicle gives.
#include "coni/common/reference.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

struct FlightRules {
  double duration_s = 20.0;
  bool stop_at_touchdown = false;  // the flight must touch down on the pad (FlightOptions)
  double lap_period_s = 0.0;       // a periodic reference's lap (0: not periodic)
};

// A fixed point: 20 s (the paper's).
FlightRules fixedPointRules();
// A fixed plan: three laps of a periodic reference, else the reference plus 5 s; a reference
// that is not periodic and ends within 5 cm of N's origin is a landing.
FlightRules fixedPlanRules(const Reference& reference);

// Throws InputError "controller.model.vehicle: ..." when the controller's thrust bound (from
// the vehicle it models) is above what the flown vehicle gives: a deliberate model error that
// the flown rotors cannot follow.
void requireThrustTheVehicleGives(const SimulatorConfig& simulator, const onboard::OnboardConfig& controller);

}  // namespace coni::sim
