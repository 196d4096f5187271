# One program for every benchmark: build/bench/coni_bench [--benchmark_filter=REGEX] [--table] [--isa=baseline]
# (scripts/bench runs them all and prints the table; docs/performance.md).
add_executable(coni_bench bench_main.cpp bench_model.cpp bench_minco.cpp bench_mpc.cpp bench_geometry.cpp bench_estimation.cpp bench_machine.cpp
  ${PROJECT_SOURCE_DIR}/tests/reference/plain_mpc.cpp)  # the plain kernels, for the before/after
target_link_libraries(coni_bench PRIVATE coni_sim coni_estimation coni_minco coni_trajectories coni_geometry benchmark::benchmark)
target_compile_definitions(coni_bench PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(coni_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
