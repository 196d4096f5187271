// The flight-log reader (sim::readFlightLogPoses, as `coni check LOG.csv --scene` uses it).
#include "coni/common/error.hpp"
#include "coni/sim/closed_loop.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = coni::fuzz::asFile(data, size);
  try {
    (void)coni::sim::looksLikeFlightLog(path);
    const auto poses = coni::sim::readFlightLogPoses(path);
    for (std::size_t k = 1; k < poses.size(); ++k)
      if (!(poses[k].t_s > poses[k - 1].t_s)) coni::fuzz::fail("the reader let time go backwards");
  } catch (const coni::InputError&) {
  }
  return 0;
}
