# One program for every benchmark: build/bench/coni_bench [--benchmark_filter=REGEX] [--table] [--isa=baseline]
# (scripts/bench runs them all and prints the table; docs/performance.md).
add_executable(coni_bench bench_main.cpp bench_model.cpp bench_minco.cpp bench_mpc.cpp bench_qp_saturated.cpp bench_geometry.cpp bench_estimation.cpp bench_machine.cpp
  ${PROJECT_SOURCE_DIR}/tests/reference/plain_mpc.cpp)  # the plain kernels, for the before/after
target_link_libraries(coni_bench PRIVATE coni_sim coni_estimation coni_minco coni_trajectories coni_geometry benchmark::benchmark)
target_compile_definitions(coni_bench PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(coni_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The instruction-count gate (docs/performance.md, "Instruction counts"): coni_instructions
# runs each workload between callgrind's collection toggles; bench/instructions.py runs it
# under valgrind, prints the counts as JSON and, with --check, holds them to
# bench/instruction_ceilings.json (more than 3 % above a ceiling fails, and so does more than
# 10 % below it: the file is kept up to date). scripts/bench --instructions prints them.
find_path(CONI_CALLGRIND_INCLUDE_DIR valgrind/callgrind.h)
find_program(CONI_VALGRIND valgrind)
coni_require(CONI_CALLGRIND_INCLUDE_DIR "valgrind (callgrind.h)" valgrind)
coni_require(CONI_VALGRIND "valgrind" valgrind)
add_executable(coni_instructions instructions.cpp)
target_link_libraries(coni_instructions PRIVATE coni_sim coni_estimation)
target_include_directories(coni_instructions PRIVATE ${CONI_CALLGRIND_INCLUDE_DIR})
string(TOUPPER "${CMAKE_BUILD_TYPE}" coni_build_type_upper)
set(coni_instruction_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${coni_build_type_upper}}")
if(CONI_NATIVE)
  string(APPEND coni_instruction_flags " CONI_NATIVE")
endif()
if(CONI_SANITIZE OR CONI_FUZZ)
  string(APPEND coni_instruction_flags " CONI_SANITIZE")
endif()
string(STRIP "${coni_instruction_flags}" coni_instruction_flags)
target_compile_definitions(coni_instructions PRIVATE CONI_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  CONI_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}" CONI_CXX_FLAGS="${coni_instruction_flags}")
if(CONI_BUILD_TESTS)
  add_test(NAME instructions COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/instructions.py --check
           ${CMAKE_CURRENT_SOURCE_DIR}/instruction_ceilings.json --program $<TARGET_FILE:coni_instructions> --valgrind ${CONI_VALGRIND})
  # 77: the counts do not apply here (another compiler, flags or kernel variant): said so, skipped.
  set_tests_properties(instructions PROPERTIES LABELS instructions SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# bench/compare.py (two trees' benchmarks alternated in one run) against stand-in programs
# whose numbers are known.
if(CONI_BUILD_TESTS)
  add_test(NAME bench_compare COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_test.py)
endif()
