add_executable(coni
  main.cpp
  arguments.cpp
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
  export_command.cpp)
target_link_libraries(coni PRIVATE coni_study coni_sim coni_trajectories coni_geometry coni_playback coni_export)
# Where the shipped specs are found: beside an installed coni (bin/../share/coni), else the source tree.
file(RELATIVE_PATH coni_data_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CONI_INSTALL_DATADIR})
target_compile_definitions(coni PRIVATE CONI_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CONI_DATA_FROM_BIN="${coni_data_from_bin}")
install(TARGETS coni RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The sweep report's figure script, found beside an installed coni (share/coni/sweep-figures).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/sweep-figures DESTINATION ${CONI_INSTALL_DATADIR})
