// Writes a real flight's log for the playback tests: the shipped landing flown in the
// simulator over a circling target (v 1 m/s, omega 0.31 rad/s, seed 1, until touchdown),
// written by the library's writer as `coni onboard -o` writes one (FlightLogContent::kOnboard:
// no truth group). Deterministic: the simulator draws from its seeded generator.
//   playback_onboard_log LANDING.csv OUT.csv
#include <exception>
#include <iostream>
#include <string>

#include "coni/common/json.hpp"
#include "coni/common/reference.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_log.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: playback_onboard_log LANDING.csv OUT.csv\n";
    return 2;
  }
  try {
    const std::string reference_path = argv[1];
    coni::sim::SimulatorConfig config;
    config.motion.type = "circle";
    config.motion.speed_mps = 1.0;
    config.motion.yaw_rate_radps = 0.31;
    config.seed = 1;
    coni::sim::FlightOptions options;
    options.duration_s = 12.0;
    options.stop_at_touchdown = true;
    const coni::sim::FlightResult result =
        coni::sim::flyPaperLoop(config, coni::mpc::FixedPlanWindow(coni::readReference(reference_path)), options);
    // A run line of what the onboard computer knows (no truth metric), as coni onboard's.
    coni::JsonWriter run;
    run.beginObject();
    run.beginObject("inputs").value("scheme", "fixed-plan").value("reference", reference_path).endObject();
    run.value("outcome", "completed").value("steps", static_cast<std::uint64_t>(result.log.size())).endObject();
    coni::sim::writeFlightLog(argv[2], result.log, run.text(), coni::sim::FlightLogContent::kOnboard);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 3;
  }
  return 0;
}
