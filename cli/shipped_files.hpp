#pragma once
#include <string>

namespace coni::cli {

// The path of a shipped spec or scene (trajectories/NAME): the installed copy beside the
// executable when there is one, else the source tree's.
std::string shippedFile(const std::string& name);

}  // namespace coni::cli
