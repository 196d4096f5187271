coni_add_library(estimation
  SOURCES src/frame_filter.cpp src/error_state.cpp src/relative_state_estimator.cpp
  PUBLIC_DEPS coni_mpc coni_common)
# The kernels' four-double vectors pass between always-inlined helpers only, never across a
# call that another build of them could make: GCC's note on their ABI does not apply.
target_compile_options(coni_estimation PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
