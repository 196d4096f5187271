add_library(coni_minco src/minco.cpp src/extrema.cpp src/planner.cpp)
target_include_directories(coni_minco PUBLIC include)
target_link_libraries(coni_minco PUBLIC coni_common PRIVATE coni_flatness)
