// The scene parser (geometry::loadScene: YAML, lists of rings and boxes, validate()).
#include "coni/geometry/scene.hpp"
#include "fuzz_config_round_trip.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  coni::geometry::Scene scene;
  try {
    scene = coni::geometry::loadScene(coni::fuzz::asFile(data, size));
  } catch (const coni::InputError&) {
    return 0;
  }
  coni::fuzz::expectRoundTrip(scene);
  return 0;
}
