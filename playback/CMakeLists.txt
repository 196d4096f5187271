# The playback page generator. Its page code (web/src) is bundled with its npm dependencies
# (package-lock.json; scripts/setup runs `npm ci` here) into one script compiled into the
# library, so `coni playback` needs neither node nor files at run time.
find_program(CONI_NODE NAMES node nodejs)
if(NOT CONI_NODE)
  message(FATAL_ERROR "coni: Node.js not found: install the Debian packages 'nodejs' and 'npm' (scripts/setup does)")
endif()
coni_require_npm_modules(${CMAKE_CURRENT_SOURCE_DIR})
set(lock ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json)
set(stamp ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/.coni-lock-sha256)

file(GLOB web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/src/*)
set(assets ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${assets}
  COMMAND ${CONI_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/bundle.mjs ${assets}
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/web/bundle.mjs ${lock} ${stamp}
  COMMENT "Bundling the playback page (playback/web with three.js and uPlot, esbuild)"
  VERBATIM)

coni_add_library(playback
  SOURCES src/flight_log.cpp src/page.cpp src/flight_page.cpp ${assets}
  PUBLIC_DEPS coni_common coni_geometry coni_sim  # sim: flight_page.hpp takes a flight
  PRIVATE_DEPS coni_mpc)
target_include_directories(coni_playback PRIVATE src)
