# The paper's study: many flights over the (r, v, omega) grid, resumable, sharded, and their
# figures. It sits above sim/: nothing below includes it. (std::thread needs no extra library
# with glibc 2.34 and later.)
coni_add_library(study
  SOURCES src/sweep_spec.cpp src/results.cpp src/sweep.cpp src/report.cpp src/paper_table.cpp
  PUBLIC_DEPS coni_sim coni_common
  PRIVATE_DEPS coni_trajectories)
