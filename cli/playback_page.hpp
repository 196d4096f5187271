#pragma once
// coni fly --playback: a flight's page, straight from the flight (playback/src/flight_page.cpp).
#include "coni/playback/flight_page.hpp"

namespace coni::cli {

using playback::writeFlightPage;  // the page of a flight, from the flight (coni/playback/flight_page.hpp)

}  // namespace coni::cli
