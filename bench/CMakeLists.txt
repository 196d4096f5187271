add_executable(coni_bench bench_model.cpp)
target_link_libraries(coni_bench PRIVATE coni_sim benchmark::benchmark)
