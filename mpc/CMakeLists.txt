add_library(coni_mpc src/relative_model.cpp)
target_include_directories(coni_mpc PUBLIC include)
target_link_libraries(coni_mpc PUBLIC coni_common)
