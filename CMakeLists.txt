cmake_minimum_required(VERSION 3.21)
project(coni VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
# Tuning for the build machine (AVX2, FMA) makes the controller step about a third faster;
# it is off by default because GCC 12 then warns (falsely) inside Eigen, and the binary
# would not run on an older CPU. See README.
option(CONI_NATIVE "tune the build for this machine's CPU (-march=native -mno-avx512f)" OFF)
if(CONI_NATIVE)
  add_compile_options(-march=native -mno-avx512f)
endif()
# Sanitizers: every report is fatal. scripts/sanitizer-build makes the tree that scripts/test's
# sanitizer stage and scripts/fuzz share (build-asan: clang, CONI_FUZZ, which also instruments
# for libFuzzer's coverage and adds the fuzz/ targets); CONI_SANITIZE alone works with gcc too.
option(CONI_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CONI_FUZZ "build the libFuzzer targets of fuzz/ (clang; implies CONI_SANITIZE)" OFF)
# UBSan's pointer-overflow check is left out: it reports pointer arithmetic that wraps the
# address space, which ASan's check of every access covers for any pointer that is used, and
# with ASan it cost clang 3 to 4 times the compile of the vector kernels (riccati_qp.cpp: 151 s
# of CPU, 47 s without it, 7 s unsanitised) and 11 to 14 % elsewhere.
if(CONI_SANITIZE OR CONI_FUZZ)
  set(coni_sanitizers -fsanitize=address,undefined -fno-sanitize=pointer-overflow -fno-sanitize-recover=undefined)
  add_compile_options(${coni_sanitizers} -fno-omit-frame-pointer)
  add_link_options(${coni_sanitizers})
endif()
if(CONI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "coni: CONI_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/sanitizer-build does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# Tests and benchmarks need GoogleTest and Google Benchmark; a build that only installs the
# libraries (or a project that adds this one) needs neither. scripts/build turns both on.
option(CONI_BUILD_TESTS "build the test suite (needs GoogleTest)" OFF)
option(CONI_BUILD_BENCHMARKS "build the benchmarks (needs Google Benchmark)" OFF)
# The Python module (python/, pybind11) links the libraries into a shared object, so they are
# then compiled position-independent; scripts/build turns it on.
option(CONI_BUILD_PYTHON "build the Python module coni (needs pybind11 and python3-dev)" OFF)
# The controller as a vehicle's computer runs it, and nothing else: the rooms common, vehicles,
# mavlink, mpc (without its Ipopt reference solver), estimation, onboard and px4, and with
# CONI_BUILD_TESTS their unit tests (coni_controller_tests) and the kernels' results program.
# For cross builds (scripts/cross-test): no CGAL, Ipopt, CLI11, simulator, sweeps, playback,
# command line, benchmarks or fuzzing, so none of their libraries is needed for the target.
option(CONI_CONTROLLER_ONLY "build only the controller's rooms and their unit tests (cross builds)" OFF)
if(CONI_CONTROLLER_ONLY AND (CONI_BUILD_BENCHMARKS OR CONI_FUZZ OR CONI_BUILD_PYTHON))
  message(FATAL_ERROR "coni: CONI_CONTROLLER_ONLY builds no benchmarks, fuzz targets or Python module: configure without CONI_BUILD_BENCHMARKS, CONI_FUZZ and CONI_BUILD_PYTHON")
endif()
# The mpc room's Ipopt backend (solver: ipopt), the reference optimum of the tests and studies.
set(CONI_WITH_IPOPT ON)
if(CONI_CONTROLLER_ONLY)
  set(CONI_WITH_IPOPT OFF)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Every dependency is a Debian package; scripts/setup installs them. A miss names the package.
function(coni_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "coni: ${what} not found: install the Debian package '${package}' (scripts/setup does)")
  endif()
endfunction()

find_package(Eigen3 3.3 CONFIG QUIET)
coni_require(Eigen3_FOUND "Eigen3" libeigen3-dev)
find_package(yaml-cpp CONFIG QUIET)
coni_require(yaml-cpp_FOUND "yaml-cpp" libyaml-cpp-dev)
find_package(nlohmann_json 3.11 CONFIG QUIET)
coni_require(nlohmann_json_FOUND "nlohmann-json 3.11" nlohmann-json3-dev)
if(NOT CONI_CONTROLLER_ONLY)
  find_package(CLI11 2.1 CONFIG QUIET)
  coni_require(CLI11_FOUND "CLI11 2.1" libcli11-dev)
  find_package(PkgConfig QUIET)
  coni_require(PKG_CONFIG_FOUND "pkg-config" pkg-config)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
  coni_require(IPOPT_FOUND "Ipopt (pkg-config ipopt)" coinor-libipopt-dev)
  find_package(CGAL CONFIG QUIET)
  coni_require(CGAL_FOUND "CGAL" libcgal-dev)
endif()
if(CONI_BUILD_TESTS)
  find_package(GTest CONFIG QUIET)
  coni_require(GTest_FOUND "GoogleTest" libgtest-dev)
endif()
if(CONI_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG QUIET)
  coni_require(benchmark_FOUND "Google Benchmark" libbenchmark-dev)
endif()

# coni_require_npm_modules(FOLDER): FOLDER's node_modules must be what its package-lock.json
# locks. scripts/setup runs `npm ci` there and then writes the lock file's hash into
# node_modules/.coni-lock-sha256; a missing or different hash means missing or stale modules.
function(coni_require_npm_modules folder)
  set(lock ${folder}/package-lock.json)
  set(stamp ${folder}/node_modules/.coni-lock-sha256)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${lock})
  file(SHA256 ${lock} lock_hash)
  if(EXISTS ${stamp})
    file(READ ${stamp} installed_hash)
    string(STRIP "${installed_hash}" installed_hash)
  endif()
  if(NOT EXISTS ${stamp} OR NOT installed_hash STREQUAL lock_hash)
    file(RELATIVE_PATH name ${PROJECT_SOURCE_DIR} ${folder})
    message(FATAL_ERROR "coni: ${name}/node_modules is missing or older than ${name}/package-lock.json: run scripts/setup (it runs npm ci in ${name}/)")
  endif()
endfunction()

# coni_add_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]): the library of the
# folder NAME, target coni_NAME (coni::NAME, here and for find_package(coni) users), its
# public headers in NAME/include/coni/NAME/, installed and exported.
function(coni_add_library name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS")
  add_library(coni_${name} ${arg_SOURCES})
  add_library(coni::${name} ALIAS coni_${name})
  set_target_properties(coni_${name} PROPERTIES EXPORT_NAME ${name})
  if(CONI_BUILD_PYTHON)
    # Linked into the module's shared object. -fno-semantic-interposition keeps the code as a
    # static link compiles it (calls within the library inlined as without -fPIC), so that the
    # instruction-count gate measures the same code either way.
    set_target_properties(coni_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(coni_${name} PRIVATE -fno-semantic-interposition)
  endif()
  target_include_directories(coni_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(coni_${name} PUBLIC ${arg_PUBLIC_DEPS} PRIVATE ${arg_PRIVATE_DEPS})
  install(TARGETS coni_${name} EXPORT coniTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# coni_precompile_headers(TARGET [HEADER ...]): Eigen and the standard headers most sources
# include, plus HEADER ..., parsed once for all of TARGET's sources instead of once a source.
# For the targets of many sources whose compile is mostly parsing (measured at -O3: CLI11 alone
# is 10 s of CPU a command file, Eigen and the standard library 4 to 7 s a source); with 2
# cores in CI, every second of parsing repeated across files is half a second of the run.
function(coni_precompile_headers target)
  target_precompile_headers(${target} PRIVATE
    <Eigen/Dense> <algorithm> <cmath> <cstdint> <cstdio> <filesystem> <functional> <limits> <map>
    <memory> <optional> <set> <sstream> <string> <vector> ${ARGN})
endfunction()

# coni_embed_texts(HEADER PREFIX DIRECTORY NAMES name ... | FILES file ...): files of DIRECTORY,
# verbatim, as string constants in the generated HEADER, so that a library needs no source tree
# once installed: DIRECTORY/NAME.yaml as PREFIX<Name> (the simulator profiles, the controller
# presets, the vehicles), DIRECTORY/FILE as PREFIX<Stem><Ext> (report.css: PREFIX ReportCss; the
# sweep report's style and script). A file is read when CMake configures, and an edit configures
# again; the header is rewritten only when its text changes, so nothing else recompiles.
function(coni_embed_texts)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "HEADER;PREFIX;DIRECTORY" "NAMES;FILES")
  set(entries)
  foreach(name ${arg_NAMES})
    list(APPEND entries "${name}.yaml|${name}")
  endforeach()
  foreach(file ${arg_FILES})
    string(REGEX REPLACE "[.-]" ";" words "${file}")
    set(name "")
    foreach(word ${words})
      string(SUBSTRING "${word}" 0 1 first)
      string(TOUPPER "${first}" first)
      string(SUBSTRING "${word}" 1 -1 rest)
      string(APPEND name "${first}${rest}")
    endforeach()
    list(APPEND entries "${file}|${name}")
  endforeach()
  set(text "#pragma once\n// Generated by CMake from ${arg_DIRECTORY}: do not edit.\n")
  foreach(entry ${entries})
    string(REPLACE "|" ";" entry "${entry}")
    list(GET entry 0 file_name)
    list(GET entry 1 name)
    set(file "${arg_DIRECTORY}/${file_name}")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${file}")
    file(READ "${file}" content)
    string(FIND "${content}" ")coni_text\"" cut)
    if(NOT cut EQUAL -1)
      message(FATAL_ERROR "coni: ${file} contains the raw-string delimiter ')coni_text\"': it cannot be embedded")
    endif()
    string(SUBSTRING "${name}" 0 1 first)
    string(TOUPPER "${first}" first)
    string(SUBSTRING "${name}" 1 -1 rest)
    string(APPEND text "inline constexpr const char* ${arg_PREFIX}${first}${rest} = R\"coni_text(${content})coni_text\";\n")
  endforeach()
  if(EXISTS "${arg_HEADER}")
    file(READ "${arg_HEADER}" written)
  endif()
  if(NOT written STREQUAL text)  # file(WRITE), not file(CONFIGURE): no @VAR@ is replaced in a text
    file(WRITE "${arg_HEADER}" "${text}")
  endif()
endfunction()

# Where an installed coni finds its shipped specs and scenes, relative to the executable.
set(CONI_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/coni)

# The controller's rooms, in the order their dependencies need (CONI_CONTROLLER_ONLY stops there).
add_subdirectory(common)
add_subdirectory(vehicles)
add_subdirectory(mavlink)
add_subdirectory(mpc)
add_subdirectory(estimation)
add_subdirectory(onboard)
add_subdirectory(px4)
if(NOT CONI_CONTROLLER_ONLY)
  add_subdirectory(minco)
  add_subdirectory(flatness)
  add_subdirectory(geometry)
  add_subdirectory(link)
  add_subdirectory(sim)
  add_subdirectory(vehicle_sim)
  add_subdirectory(trajectories)
  add_subdirectory(study)
  add_subdirectory(playback)
  add_subdirectory(runtime)
  add_subdirectory(export)
  add_subdirectory(cli)
  if(CONI_BUILD_PYTHON)
    add_subdirectory(python)
  endif()

  # The package (find_package(coni)) is the whole toolkit's: its config needs CGAL, Ipopt and
  # the shipped specs, which a controller-only build leaves out.
  install(EXPORT coniTargets NAMESPACE coni:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coni)
  configure_package_config_file(cmake/coniConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/coniConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coni PATH_VARS CONI_INSTALL_DATADIR)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/coniConfigVersion.cmake COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coniConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/coniConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coni)
endif()

if(CONI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CONI_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CONI_FUZZ)
  add_subdirectory(fuzz)
endif()
