#pragma once
// The ring clearance as it was before its refinement was made fast (the scan's every eighth
// angle, then every angle of the spans that may hold the minimum, then golden section from
// each scan minimum to an angle bracket of 1e-10 rad per metre), kept for tests only: the
// fast geometry::ringClearance must give the same clearance.
#include "coni/geometry/clearance.hpp"

namespace coni::geometry::plain {

double ringClearance(const BodyConfig& body, const Pose& pose, const RingConfig& ring);

}  // namespace coni::geometry::plain
