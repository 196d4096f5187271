#pragma once
// What coni fly and coni onboard read alike: the --point option and the check of a --ref
// against the controller's limits (coni check's test), so that both refuse the same input the
// same way.
#include <string>

#include <Eigen/Core>

#include "coni/common/reference.hpp"
#include "coni/mpc/controller_config.hpp"
#include "coni/study/single_flight.hpp"

namespace coni::cli {

// "X,Y,Z" in metres in N, each within +-100 m, given by option --OPTION; throws InputError naming it otherwise.
Eigen::Vector3d parsePointOption(const std::string& option, const std::string& text);

// "PATH: fails coni check ...; --force flies it anyway": coni fly's check, in study/.
using study::requireReferenceWithinLimits;

}  // namespace coni::cli
