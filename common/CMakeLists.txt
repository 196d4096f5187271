coni_add_library(common
  SOURCES src/config.cpp src/config_json.cpp src/json.cpp src/json_read.cpp src/rotation.cpp src/random.cpp src/files.cpp
          src/error.cpp src/reference.cpp src/csv.cpp src/text.cpp
  PUBLIC_DEPS Eigen3::Eigen
  # nlohmann-json is header-only and included by src/json_read.cpp alone: BUILD_INTERFACE keeps it
  # out of the exported targets, so that a find_package(coni) user needs no nlohmann-json.
  PRIVATE_DEPS yaml-cpp $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
