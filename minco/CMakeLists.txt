coni_add_library(minco
  SOURCES src/banded.cpp src/minco.cpp src/extrema.cpp src/planner.cpp
  PUBLIC_DEPS coni_common
  PRIVATE_DEPS PkgConfig::IPOPT)
