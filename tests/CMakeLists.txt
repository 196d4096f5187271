include(GoogleTest)

add_executable(coni_tests
  test_rotation.cpp
  test_config.cpp
  test_jet.cpp
  test_relative_model.cpp
  test_target_motion.cpp
  test_sensors.cpp
  test_quadrotor.cpp
  test_model_check.cpp
  test_minco.cpp
  test_planner.cpp
  test_flatness.cpp
  test_trajectories.cpp
  test_riccati_qp.cpp
  test_controller.cpp
  test_geometry.cpp
  test_ring_crossing.cpp
  test_estimation.cpp
  test_estimation_frame.cpp
  test_realism.cpp
  test_faults.cpp)
target_link_libraries(coni_tests PRIVATE coni_sim coni_estimation coni_minco coni_flatness coni_trajectories coni_geometry GTest::gtest_main)
target_compile_definitions(coni_tests PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coni_tests DISCOVERY_TIMEOUT 60)

# The command line as a user meets it: exit codes, one-line errors, --json.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:coni>)

# Counts every allocation in its process, so it is a program of its own.
add_executable(coni_allocation_tests test_no_allocation.cpp)
target_link_libraries(coni_allocation_tests PRIVATE coni_mpc GTest::gtest_main)
gtest_discover_tests(coni_allocation_tests DISCOVERY_TIMEOUT 60)

# MINCO's solve and gradients, counted the same way.
add_executable(coni_minco_allocation_tests test_minco_no_allocation.cpp)
target_link_libraries(coni_minco_allocation_tests PRIVATE coni_minco GTest::gtest_main)
gtest_discover_tests(coni_minco_allocation_tests DISCOVERY_TIMEOUT 60)

# The estimator's step, counted the same way.
add_executable(coni_estimation_allocation_tests test_estimation_allocation.cpp)
target_link_libraries(coni_estimation_allocation_tests PRIVATE coni_estimation GTest::gtest_main)
gtest_discover_tests(coni_estimation_allocation_tests DISCOVERY_TIMEOUT 60)

# coni as a library: install into a temporary prefix and build a consumer with find_package(coni).
add_test(NAME install_and_consume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})

# Every coni command shown in README.md and docs/ parses as the program's --help says.
add_test(NAME docs_commands COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_commands_test.py $<TARGET_FILE:coni> ${PROJECT_SOURCE_DIR})
