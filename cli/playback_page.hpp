#pragma once
// coni fly --playback: a flight's page, straight from the flight (cli/playback_command.cpp).
#include <string>

#include "coni/geometry/scene.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/run_report.hpp"

namespace coni::cli {

// The page of the flight's log exactly as `coni playback LOG.csv` would make it from the log
// written with -o (`log_name`), with the reference (none: no samples) and the scene that were flown.
void writeFlightPage(const std::string& page_path, const std::string& log_name, const sim::FlightResult& result,
                     const sim::RunInputs& inputs, const Reference& reference, const geometry::Scene& scene);

}  // namespace coni::cli
