add_library(coni_trajectories src/spec.cpp src/check.cpp src/yaw_profile.cpp)
target_include_directories(coni_trajectories PUBLIC include)
target_link_libraries(coni_trajectories PUBLIC coni_common coni_minco coni_flatness)
