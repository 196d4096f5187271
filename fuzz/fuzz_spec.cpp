// The trajectory spec parser (trajectories::loadSpec: YAML, unknown keys, validate()).
#include "coni/trajectories/spec.hpp"
#include "fuzz_config_round_trip.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  coni::trajectories::TrajectorySpec spec;
  try {
    spec = coni::trajectories::loadSpec(coni::fuzz::asFile(data, size), {});
  } catch (const coni::InputError&) {
    return 0;
  }
  coni::fuzz::expectRoundTrip(spec);
  return 0;
}
