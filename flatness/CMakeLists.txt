add_library(coni_flatness src/flatness.cpp)
target_include_directories(coni_flatness PUBLIC include)
target_link_libraries(coni_flatness PUBLIC coni_common)
