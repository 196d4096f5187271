coni_add_library(estimation
  SOURCES src/frame_filter.cpp src/error_state.cpp src/relative_state_estimator.cpp
  PUBLIC_DEPS coni_mpc coni_common)
