coni_add_library(minco
  SOURCES src/minco.cpp src/extrema.cpp src/limit_kinds.cpp src/lbfgs.cpp src/objective.cpp src/planner.cpp
  PUBLIC_DEPS coni_common
  PRIVATE_DEPS coni_flatness)
