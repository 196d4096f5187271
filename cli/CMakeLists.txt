# The command line's layer over CLI11, apart so that tests/ checks its errors; not installed
# (the libraries' users need no CLI11).
add_library(coni_command_line STATIC command_line.cpp)
target_include_directories(coni_command_line PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coni_command_line PUBLIC CLI11::CLI11 PRIVATE coni_common)

add_executable(coni
  main.cpp
  shipped_files.cpp
  model_check_command.cpp
  sim_config_command.cpp
  author_command.cpp
  check_command.cpp
  fly_command.cpp
  paper_table_command.cpp
  sweep_command.cpp
  controller_config_command.cpp
  scene_report.cpp
  playback_command.cpp
  onboard_command.cpp
  vehicle_sim_command.cpp
  export_command.cpp
  flight_inputs.cpp)
# CLI11 is headers only: parsing it is half of a command file's compile (10 s of CPU at -O3).
coni_precompile_headers(coni <CLI/CLI.hpp>)
target_link_libraries(coni PRIVATE coni_command_line coni_runtime coni_vehicle_sim coni_export coni_study coni_sim coni_trajectories coni_geometry coni_playback)
# Where the shipped specs are found: beside an installed coni (bin/../share/coni), else the source tree.
file(RELATIVE_PATH coni_data_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CONI_INSTALL_DATADIR})
target_compile_definitions(coni PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CONI_DATA_FROM_BIN="${coni_data_from_bin}")
install(TARGETS coni RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The sweep report's figure script, found beside an installed coni (share/coni/sweep-figures).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/sweep-figures DESTINATION ${CONI_INSTALL_DATADIR})
