// The config parser (YamlConfigReader::fromString, as every --sim-config / --controller-config
// file is read): the same bytes as a simulator config and as a controller config.
#include "coni/mpc/ocp.hpp"
#include "coni/sim/simulator.hpp"
#include "fuzz_config_round_trip.hpp"

namespace {

template <class Config>
void fuzzOne(const std::string& text) {
  Config config;
  try {
    coni::loadConfigText(text, "fuzz.yaml", {}, config);
  } catch (const coni::InputError&) {
    return;
  }
  coni::fuzz::expectRoundTrip(config);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = coni::fuzz::asText(data, size);
  fuzzOne<coni::sim::SimulatorConfig>(text);
  fuzzOne<coni::mpc::ControllerConfig>(text);
  return 0;
}
