coni_add_library(mpc
  SOURCES src/relative_model.cpp src/riccati_qp.cpp src/ocp.cpp src/reference_window.cpp src/controller.cpp
          src/ocp_ipopt.cpp
  PUBLIC_DEPS coni_common
  PRIVATE_DEPS PkgConfig::IPOPT)
