coni_add_library(common
  SOURCES src/config.cpp src/config_json.cpp src/json.cpp src/rotation.cpp src/random.cpp src/files.cpp
          src/error.cpp src/reference.cpp src/csv.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
