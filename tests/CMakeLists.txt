include(GoogleTest)

# The controller's kernels on fixed seeded inputs, written exactly, and the comparison of two
# such files (scripts/cross-test: x86-64's baseline variant against an aarch64 build).
add_executable(coni_kernel_results kernel_results.cpp)
target_link_libraries(coni_kernel_results PRIVATE coni_onboard)

# A controller-only build (CONI_CONTROLLER_ONLY, the cross builds) has the unit tests of its
# rooms that need nothing else: no simulator, no trajectories, no files of the source tree
# (they run where the tree may not be), and no Ipopt. scripts/cross-test runs them under qemu.
# Not test_files.cpp: two of its tests (a writer forked and killed mid-write, a pipe reopened
# through /proc/self/fd) hung under qemu-user here; they test POSIX file handling, not the
# controller's arithmetic, and run natively in the release suite. A hang fails by its timeout.
if(CONI_CONTROLLER_ONLY)
  add_executable(coni_controller_tests
    test_rotation.cpp
    test_relative_model.cpp
    test_riccati_qp.cpp
    test_estimation_fast.cpp
    reference/plain_estimator.cpp
    test_onboard_config.cpp
    test_mavlink.cpp
    test_px4.cpp)
  target_include_directories(coni_controller_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(coni_controller_tests PRIVATE coni_onboard coni_px4 coni_mavlink GTest::gtest_main)
  # CONI_TESTS_WITH_SIMULATOR 0: a test file shared with coni_tests leaves out its cases that fly
  # the simulator (test_riccati_qp.cpp's QPs captured from the benchmark's flights).
  target_compile_definitions(coni_controller_tests PRIVATE CONI_WITH_IPOPT=$<BOOL:${CONI_WITH_IPOPT}> CONI_TESTS_WITH_SIMULATOR=0)
  gtest_discover_tests(coni_controller_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 300)
  foreach(room mpc estimation mavlink)
    set(file test_${room}_allocation.cpp)
    if(room STREQUAL mpc)
      set(file test_no_allocation.cpp)
    endif()
    add_executable(coni_${room}_allocation_tests ${file} support/counting_new.cpp)
    target_include_directories(coni_${room}_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(coni_${room}_allocation_tests PRIVATE coni_${room} GTest::gtest_main)
    gtest_discover_tests(coni_${room}_allocation_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 300)
  endforeach()
  return()
endif()

add_executable(coni_tests
  test_rotation.cpp
  test_config.cpp
  test_config_docs.cpp
  test_files.cpp
  test_round_trip.cpp
  test_jet.cpp
  test_relative_model.cpp
  test_target_motion.cpp
  test_sensors.cpp
  test_quadrotor.cpp
  test_model_check.cpp
  test_minco.cpp
  test_planner.cpp
  test_lbfgs.cpp
  test_flatness.cpp
  test_trajectories.cpp
  test_riccati_qp.cpp
  test_fast_kernels.cpp
  reference/plain_mpc.cpp
  reference/plain_ring_clearance.cpp
  test_controller.cpp
  test_geometry.cpp
  test_contact.cpp
  test_ring_crossing.cpp
  test_estimation.cpp
  test_estimation_fast.cpp
  reference/plain_estimator.cpp
  test_estimation_frame.cpp
  test_realism.cpp
  test_faults.cpp
  test_onboard.cpp
  test_onboard_config.cpp
  test_flight_log_bias.cpp
  test_px4.cpp
  test_study.cpp
  test_playback.cpp
  test_vehicle.cpp
  test_mavlink.cpp
  test_link.cpp
  test_link_clock.cpp
  test_runtime_mission.cpp
  test_runtime_inputs.cpp
  test_runtime_loop.cpp
  test_command_line.cpp
  test_vehicle_sim.cpp
  test_vehicle_sim_link.cpp
  test_export.cpp)
target_link_libraries(coni_tests PRIVATE coni_runtime coni_vehicle_sim coni_px4 coni_mavlink coni_link coni_study coni_sim coni_estimation coni_minco coni_flatness coni_trajectories coni_geometry coni_playback coni_command_line coni_export GTest::gtest_main)
target_compile_definitions(coni_tests PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CONI_WITH_IPOPT=$<BOOL:${CONI_WITH_IPOPT}>
                                             CONI_TESTS_WITH_SIMULATOR=1)
# The headers nearly every test file includes, parsed once for all of them: without this,
# parsing them is about a third of a test file's compile time (measured: 1.5 to 4.5 s of CPU
# of 8 to 11 s per file at -O3), in the release tree and again in the sanitizer tree.
coni_precompile_headers(coni_tests <gtest/gtest.h> <cstring> <fstream> <numbers> <random>)
gtest_discover_tests(coni_tests DISCOVERY_TIMEOUT 60)

# The command line as a user meets it: exit codes, one-line errors, --json.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:coni>)
# What the CLI writes (configs, references, flight logs), the CLI reads back.
add_test(NAME cli_round_trip COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/round_trip_cli.sh $<TARGET_FILE:coni>)

# The rotor-drag fit of docs/vehicle-description.md recovers a simulated vehicle's drag.
add_test(NAME fit_rotor_drag COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fit_rotor_drag_test.sh $<TARGET_FILE:coni> ${PROJECT_SOURCE_DIR})

# The adversarial run (docs/testing.md): a gate of scripts/test's release stage (~2 min).
# Alone: cd build && ctest -L adversarial --output-on-failure
add_test(NAME adversarial COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/adversarial/run $<TARGET_FILE:coni>)
set_tests_properties(adversarial PROPERTIES LABELS adversarial TIMEOUT 900)
if(CONI_SANITIZE OR CONI_FUZZ)  # the sanitizers reserve terabytes of address space: no ulimit -v
  set_tests_properties(adversarial PROPERTIES ENVIRONMENT ADVERSARIAL_MEMORY_KIB=0)
endif()

# coni sweep: resume after SIGKILL, torn rows, shards and merge, the report's replay command.
add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh $<TARGET_FILE:coni>)
# scripts/slurm-sweep against a real single-node Slurm it starts itself; skipped (77) when the
# daemons cannot start here.
add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:coni> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# The sweep report's page script (study/web/report.js) on a report coni writes, in Node with a
# stand-in for the DOM calls it makes: the clicked cell's runs and replay commands; then the
# pages in a real browser (Debian's Chromium driven by playwright-core): panels and letters,
# sizes and tick labels, the printed values and the scale, a replay flown again. Screenshots
# stay in build/sweep-report-test/.
add_test(NAME sweep_report_page
         COMMAND bash ${PROJECT_SOURCE_DIR}/study/test/report_page_test.sh $<TARGET_FILE:coni> ${CMAKE_BINARY_DIR}/sweep-report-test)
set_tests_properties(sweep_report_page PROPERTIES ENVIRONMENT "CONI_NODE=${CONI_NODE}" TIMEOUT 300)

# Counts every allocation in its process, so it is a program of its own.
add_executable(coni_allocation_tests test_no_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_allocation_tests PRIVATE coni_mpc GTest::gtest_main)
gtest_discover_tests(coni_allocation_tests DISCOVERY_TIMEOUT 60)

# MINCO's solve and gradients, counted the same way.
add_executable(coni_minco_allocation_tests test_minco_no_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_minco_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_minco_allocation_tests PRIVATE coni_minco GTest::gtest_main)
gtest_discover_tests(coni_minco_allocation_tests DISCOVERY_TIMEOUT 60)

# The estimator's step, counted the same way.
add_executable(coni_estimation_allocation_tests test_estimation_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_estimation_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_estimation_allocation_tests PRIVATE coni_estimation GTest::gtest_main)
gtest_discover_tests(coni_estimation_allocation_tests DISCOVERY_TIMEOUT 60)

# The onboard controller's step with the estimator on, counted the same way.
add_executable(coni_onboard_allocation_tests test_onboard_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_onboard_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_onboard_allocation_tests PRIVATE coni_sim coni_onboard GTest::gtest_main)
gtest_discover_tests(coni_onboard_allocation_tests DISCOVERY_TIMEOUT 60)

# The MAVLink codec's encode, parse and decode, counted the same way.
add_executable(coni_mavlink_allocation_tests test_mavlink_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_mavlink_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_mavlink_allocation_tests PRIVATE coni_mavlink GTest::gtest_main)
gtest_discover_tests(coni_mavlink_allocation_tests DISCOVERY_TIMEOUT 60)

# The link room's send, poll and clocks over loopback UDP, counted the same way.
add_executable(coni_link_allocation_tests test_link_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_link_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_link_allocation_tests PRIVATE coni_link GTest::gtest_main)
gtest_discover_tests(coni_link_allocation_tests DISCOVERY_TIMEOUT 60)

# coni as a library: install into a temporary prefix and build a consumer with find_package(coni).
add_test(NAME install_and_consume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})

# The Python module (python/tests, pytest) from the build tree, against the coni built beside it.
if(TARGET coni_python)
  add_test(NAME python COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CONI_BIN=$<TARGET_FILE:coni>;CONI_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# Every random draw of the sources from a seeded generator: none from a global state.
add_test(NAME seeded_draws COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/seeded_draws_test.sh ${PROJECT_SOURCE_DIR})

# Every coni command shown in README.md and docs/ parses as the program's --help says.
add_test(NAME docs_commands COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_commands_test.py $<TARGET_FILE:coni> ${PROJECT_SOURCE_DIR})

# The playback page: its command line (bad logs, determinism), and the page in a real browser
# (Debian's Chromium driven by playwright-core), whose pages and screenshots stay in
# build/playback-test/.
# playback_onboard_log writes a real flight's log (no truth group) with the library's writer.
add_executable(playback_onboard_log ${PROJECT_SOURCE_DIR}/playback/test/onboard_log.cpp)
target_link_libraries(playback_onboard_log PRIVATE coni_sim coni_mpc coni_common)
add_test(NAME playback_cli COMMAND bash ${PROJECT_SOURCE_DIR}/playback/test/cli_test.sh $<TARGET_FILE:coni> $<TARGET_FILE:playback_onboard_log>)
add_test(NAME playback_browser
         COMMAND bash ${PROJECT_SOURCE_DIR}/playback/test/browser_test.sh $<TARGET_FILE:coni> ${CMAKE_BINARY_DIR}/playback-test
                 $<TARGET_FILE:playback_onboard_log>)
set_tests_properties(playback_browser PROPERTIES ENVIRONMENT "CONI_NODE=${CONI_NODE}" TIMEOUT 300)

# The MAVLink codec against an independent implementation, node-mavlink (its npm pins in
# mavlink/crosscheck/, installed by scripts/setup): each encodes with random fields what the
# other decodes, every field compared exactly.
coni_require_npm_modules(${PROJECT_SOURCE_DIR}/mavlink/crosscheck)
add_executable(coni_mavlink_crosscheck_tool mavlink_crosscheck_tool.cpp)
target_link_libraries(coni_mavlink_crosscheck_tool PRIVATE coni_mavlink)
add_test(NAME mavlink_crosscheck
         COMMAND ${CONI_NODE} ${PROJECT_SOURCE_DIR}/mavlink/crosscheck/crosscheck.mjs $<TARGET_FILE:coni_mavlink_crosscheck_tool>)

# coni onboard's loop against a fake vehicle, every allocation counted.
add_executable(coni_runtime_allocation_tests test_runtime_allocation.cpp support/counting_new.cpp)
target_include_directories(coni_runtime_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_runtime_allocation_tests PRIVATE coni_runtime GTest::gtest_main)
gtest_discover_tests(coni_runtime_allocation_tests DISCOVERY_TIMEOUT 60)
# coni export read back by @mcap/core, Foxglove's MCAP library (its npm pins in export/readback/,
# installed by scripts/setup): a landing and its truth-less twin, every schema, channel, count,
# log time and a sample of values against the log.
coni_require_npm_modules(${PROJECT_SOURCE_DIR}/export/readback)
add_test(NAME mcap_export
         COMMAND ${CONI_NODE} ${PROJECT_SOURCE_DIR}/export/readback/readback_test.mjs $<TARGET_FILE:coni> ${PROJECT_SOURCE_DIR}/trajectories)

# coni onboard against coni vehicle-sim: two processes on loopback sockets and a serial line
# through pseudo-terminals (tests/onboard_link_test.py: a hold and a landing against coni fly,
# kill -9, stale inputs, a hostile link, no --arm). Alone on the machine: its checks are on
# deadlines and on the failsafe's timing, which a neighbour's load would blur.
add_test(NAME onboard_link COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/onboard_link_test.py $<TARGET_FILE:coni>
                                   ${CMAKE_CURRENT_BINARY_DIR}/onboard_link)
set_tests_properties(onboard_link PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
