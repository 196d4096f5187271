coni_add_library(trajectories SOURCES src/spec.cpp src/check.cpp src/yaw_profile.cpp
                 PUBLIC_DEPS coni_common coni_vehicles coni_minco coni_flatness)
# The shipped specs and scenes, for an installed coni (paper-table's default landing) and its users.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CONI_INSTALL_DATADIR}/trajectories
        FILES_MATCHING PATTERN "*.yaml" PATTERN include EXCLUDE PATTERN src EXCLUDE)
