// A build without Ipopt (CONI_WITH_IPOPT off: the controller-only cross builds). The solver
// "ipopt" is refused when its config is checked (ControllerConfig::validate), so reaching
// this is a caller's bug, not a user's error.
#include <stdexcept>

#include "coni/mpc/controller.hpp"

namespace coni::mpc {

bool solveWithIpopt(const OptimalControlProblem&, const std::vector<StageReference>&, const StateVector&, Plan&, int&,
                    double) {
  throw std::logic_error("solveWithIpopt: coni was built without Ipopt (CONI_WITH_IPOPT off)");
}

}  // namespace coni::mpc
