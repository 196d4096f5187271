#pragma once
// A flight's page straight from the flight (coni fly --playback, the Python module's
// Flight.playback), as `coni playback LOG.csv` makes it from the log written of it.
#include <string>

#include "coni/common/reference.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/run_report.hpp"

namespace coni::playback {

// The page of the flight's log, named `log_name`, with the reference (none: no samples) and
// the scene (inputs.scene_path empty: none) that were flown. Written atomically.
void writeFlightPage(const std::string& page_path, const std::string& log_name, const sim::FlightResult& result,
                     const sim::RunInputs& inputs, const Reference& reference, const geometry::Scene& scene);

}  // namespace coni::playback
