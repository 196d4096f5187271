# The controller presets' YAML, built into the library as string constants.
coni_embed_texts(HEADER "${CMAKE_CURRENT_BINARY_DIR}/generated/preset_texts.hpp" PREFIX kPreset
                 DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/presets" NAMES default baseline)

# The controller as it runs on the vehicle: the MPC (mpc/) on the relative-state estimator's
# output (estimation/), and the config that composes both (docs/controller.md).
coni_add_library(onboard
  SOURCES src/onboard_config.cpp src/onboard_controller.cpp
  PUBLIC_DEPS coni_estimation coni_mpc coni_vehicles coni_common)
target_include_directories(coni_onboard PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>")
