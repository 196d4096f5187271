# The profiles' YAML, built into the library as string constants.
coni_embed_texts(HEADER "${CMAKE_CURRENT_BINARY_DIR}/generated/profile_texts.hpp" PREFIX kProfile
                 DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/profiles" NAMES ideal paper realistic)

coni_add_library(sim
  SOURCES src/effects.cpp src/faults.cpp src/profiles.cpp src/target_motion.cpp src/target_imu.cpp src/quadrotor.cpp
          src/relative_estimate.cpp src/simulator.cpp src/model_check.cpp src/closed_loop.cpp src/flight_log.cpp src/flight_start.cpp
          src/flight_judge.cpp src/flight_metrics.cpp src/flight_rules.cpp src/run_report.cpp
  PUBLIC_DEPS coni_onboard coni_vehicles coni_mpc coni_geometry coni_common)
target_include_directories(coni_sim PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>")
coni_precompile_headers(coni_sim <deque>)
