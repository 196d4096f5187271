// Authors, checks and flies the shipped landing through coni's installed libraries; exit 0
// when the reference is feasible and the quadrotor, flown by the default controller preset (as
// `coni fly` flies it), touches down on a still target.
#include <cstdio>

#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/check.hpp"
#include "coni/trajectories/spec.hpp"

int main() {
  using namespace coni;
  const trajectories::AuthorResult authored = trajectories::author(trajectories::loadSpec(LANDING_SPEC, {}), LANDING_SPEC);
  const trajectories::CheckReport check = trajectories::checkReference(authored.reference, trajectories::CheckLimits{});
  sim::FlightOptions options;
  options.duration_s = authored.reference.duration_s + 5.0;
  options.stop_at_touchdown = true;
  options.keep_log = false;
  // The CLI's defaults: the paper profile's vehicle and the controller's default preset.
  const sim::FlightResult flight = sim::fly(sim::SimulatorConfig{}, onboard::controllerPreset("default"),
                                            mpc::FixedPlanWindow(authored.reference), options);
  std::printf("samples %zu, feasible %d, mean error %.4f m, touchdown %d at %.4f m from the pad centre\n",
              authored.reference.samples.size(), check.feasible(), flight.metrics.mean_error_m,
              flight.metrics.touchdown.reached, flight.metrics.touchdown.position_error_m);
  return check.feasible() && flight.metrics.touchdown.reached && flight.metrics.touchdown.position_error_m < 0.1 ? 0 : 1;
}
