#include "coni/playback/flight_page.hpp"

#include "coni/playback/flight_log.hpp"
#include "coni/playback/page.hpp"
#include "coni/sim/flight_log.hpp"

namespace coni::playback {

void writeFlightPage(const std::string& page_path, const std::string& log_name, const sim::FlightResult& result,
                     const sim::RunInputs& inputs, const Reference& reference, const geometry::Scene& scene) {
  PageInputs page;
  page.logs.push_back(parseFlightLog(sim::formatFlightLog(result.log, sim::runJson(inputs, result.metrics)), log_name));
  // As flown, not read again (a pipe gives it once); one flown from memory has no path.
  if (!inputs.reference_path.empty() || !reference.samples.empty()) page.reference = reference;
  if (!inputs.scene_path.empty()) page.scene = scene;
  page.reference_path = inputs.reference_path;  // as the user typed them
  page.scene_path = inputs.scene_path;
  writePage(page_path, page);
}

}  // namespace coni::playback
