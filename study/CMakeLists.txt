# The paper's study: many flights over the (r, v, omega) grid, resumable, sharded, and their
# figures. It sits above sim/: nothing below includes it. (std::thread needs no extra library
# with glibc 2.34 and later.) The report page's style and script (web/) are built in verbatim:
# they use no npm package and need no bundling, and the page stays one self-contained file.
coni_embed_texts(HEADER "${CMAKE_CURRENT_BINARY_DIR}/generated/report_web.hpp" PREFIX kWeb
                 DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/web" FILES report.css report.js)

coni_add_library(study
  SOURCES src/sweep_spec.cpp src/results.cpp src/sweep.cpp src/report.cpp src/report_layout.cpp src/paper_table.cpp src/single_flight.cpp
  PUBLIC_DEPS coni_sim coni_common
  PRIVATE_DEPS coni_trajectories)
coni_precompile_headers(coni_study)
target_include_directories(coni_study PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>")
