# The Ipopt backend (solver: ipopt) only where Ipopt is there: a controller-only build
# (CONI_CONTROLLER_ONLY, the cross builds) refuses that solver by name (ControllerConfig::validate).
if(CONI_WITH_IPOPT)
  set(coni_mpc_ipopt src/ocp_ipopt.cpp)
else()
  set(coni_mpc_ipopt src/ocp_ipopt_absent.cpp)
endif()
coni_add_library(mpc
  SOURCES src/kernel_isa.cpp src/relative_model.cpp src/riccati_qp.cpp src/controller_config.cpp src/ocp.cpp src/reference_window.cpp
          src/controller.cpp ${coni_mpc_ipopt}
  PUBLIC_DEPS coni_common
  PRIVATE_DEPS $<$<BOOL:${CONI_WITH_IPOPT}>:PkgConfig::IPOPT>)
target_compile_definitions(coni_mpc PRIVATE CONI_WITH_IPOPT=$<BOOL:${CONI_WITH_IPOPT}>)
# The hot kernels' 4-double vectors (src/small_kernels.hpp) never cross a call boundary:
# GCC's note that passing them would change the ABI does not apply.
target_compile_options(coni_mpc PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
