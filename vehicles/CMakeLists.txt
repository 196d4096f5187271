# The shipped vehicle descriptions, built into the library as string constants.
coni_embed_texts(HEADER "${CMAKE_CURRENT_BINARY_DIR}/generated/vehicle_texts.hpp" PREFIX kVehicle
                 DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}" NAMES paper realistic)

# The vehicle description: a quadrotor's physical facts, for the simulator, the controller and
# the onboard link (docs/vehicle-description.md).
coni_add_library(vehicles
  SOURCES src/vehicle.cpp
  PUBLIC_DEPS coni_common)
target_include_directories(coni_vehicles PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>")
