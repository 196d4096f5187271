# One program for every benchmark: build/bench/coni_bench [--benchmark_filter=REGEX]
add_executable(coni_bench bench_model.cpp bench_minco.cpp bench_mpc.cpp bench_geometry.cpp bench_estimation.cpp)
target_link_libraries(coni_bench PRIVATE coni_sim coni_estimation coni_minco coni_trajectories coni_geometry benchmark::benchmark_main)
target_compile_definitions(coni_bench PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
