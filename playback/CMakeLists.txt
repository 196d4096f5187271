# The playback page generator. Its page code (web/src) is bundled with its npm dependencies
# (package-lock.json; scripts/setup runs `npm ci` here) into one script compiled into the
# library, so `coni playback` needs neither node nor files at run time.
find_program(CONI_NODE NAMES node nodejs)
if(NOT CONI_NODE)
  message(FATAL_ERROR "coni: Node.js not found: install the Debian packages 'nodejs' and 'npm' (scripts/setup does)")
endif()
set(modules ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
set(lock ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json)
# scripts/setup writes the lock file's hash here after `npm ci`; a different hash means stale modules.
set(stamp ${modules}/.coni-lock-sha256)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${lock})
file(SHA256 ${lock} lock_hash)
if(EXISTS ${stamp})
  file(READ ${stamp} installed_hash)
  string(STRIP "${installed_hash}" installed_hash)
endif()
if(NOT EXISTS ${stamp} OR NOT installed_hash STREQUAL lock_hash)
  message(FATAL_ERROR "coni: playback/node_modules is missing or older than playback/package-lock.json: run scripts/setup (it runs npm ci in playback/)")
endif()

file(GLOB web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/src/*)
set(assets ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${assets}
  COMMAND ${CONI_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/bundle.mjs ${assets}
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/web/bundle.mjs ${lock} ${stamp}
  COMMENT "Bundling the playback page (playback/web with three.js and uPlot, esbuild)"
  VERBATIM)

coni_add_library(playback
  SOURCES src/flight_log.cpp src/page.cpp ${assets}
  PUBLIC_DEPS coni_common coni_geometry
  PRIVATE_DEPS coni_sim coni_mpc)
target_include_directories(coni_playback PRIVATE src)
