# libFuzzer targets (CONI_FUZZ=ON, clang): each reads fuzzed bytes through a reader's real
# entry point and checks that nothing but an InputError comes out, and where a writer exists
# that what it reads, written again, reads back the same. scripts/fuzz builds and runs them.
function(coni_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY coni_fuzz_targets fuzz_${name})
endfunction()

coni_fuzz_target(reference coni_common)
coni_fuzz_target(spec coni_trajectories)
coni_fuzz_target(scene coni_geometry)
coni_fuzz_target(flight_log coni_sim)
coni_fuzz_target(config coni_sim coni_mpc)
coni_fuzz_target(mavlink coni_mavlink)

get_property(targets GLOBAL PROPERTY coni_fuzz_targets)
add_custom_target(coni_fuzz DEPENDS ${targets})
