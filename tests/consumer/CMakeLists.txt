# A project that uses an installed coni: find_package(coni), author the shipped landing, check
# it against the controller's limits, fly it in closed loop. tests/install_consumer_test.sh
# installs coni into a temporary prefix and builds this against it.
cmake_minimum_required(VERSION 3.21)
project(coni_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(coni 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE coni::trajectories coni::sim)
target_compile_definitions(consumer PRIVATE LANDING_SPEC="${CONI_DATA_DIR}/trajectories/landing.yaml")
