coni_add_library(mpc
  SOURCES src/kernel_isa.cpp src/relative_model.cpp src/riccati_qp.cpp src/controller_config.cpp src/ocp.cpp src/reference_window.cpp
          src/controller.cpp src/ocp_ipopt.cpp
  PUBLIC_DEPS coni_common
  PRIVATE_DEPS PkgConfig::IPOPT)
# The hot kernels' 4-double vectors (src/small_kernels.hpp) never cross a call boundary:
# GCC's note that passing them would change the ABI does not apply.
target_compile_options(coni_mpc PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
