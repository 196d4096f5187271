add_library(coni_mpc
  src/relative_model.cpp
  src/riccati_qp.cpp
  src/ocp.cpp
  src/reference_window.cpp
  src/controller.cpp
  src/ocp_ipopt.cpp)
target_include_directories(coni_mpc PUBLIC include)
target_link_libraries(coni_mpc PUBLIC coni_common PRIVATE PkgConfig::IPOPT)
