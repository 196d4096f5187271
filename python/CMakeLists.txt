# The Python module `coni` (pybind11) over the libraries: the extension _coni plus the package
# coni/ (its Python layer, type stubs, py.typed) laid out in build/python/coni/, so that
# PYTHONPATH=build/python imports it, and installed where Debian's python3 finds it.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the python3 the module is built for (Debian's)")
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
coni_require(Python3_FOUND "Python 3 and its headers" python3-dev)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
coni_require(pybind11_FOUND "pybind11" pybind11-dev)

set(package_dir ${PROJECT_BINARY_DIR}/python/coni)
# NO_EXTRAS: no link-time optimisation or stripping (the libraries are linked as compiled; a faster build)
pybind11_add_module(coni_python MODULE NO_EXTRAS
  src/module.cpp src/errors.cpp src/flight.cpp src/reference.cpp src/onboard.cpp src/sweep.cpp)
set_target_properties(coni_python PROPERTIES OUTPUT_NAME _coni LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(coni_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# pybind11 is headers only, and templates: parsed once for the six binding files.
coni_precompile_headers(coni_python <pybind11/pybind11.h> <pybind11/numpy.h> <pybind11/stl.h> <pybind11/eigen.h> <pybind11/stl/filesystem.h>)
target_link_libraries(coni_python PRIVATE coni_study coni_playback coni_sim coni_trajectories coni_geometry coni_onboard coni_common)

# The package's Python files beside the extension, copied when they change.
set(package_files __init__.py __init__.pyi _coni.pyi py.typed)
foreach(file ${package_files})
  configure_file(coni/${file} ${package_dir}/${file} COPYONLY)
endforeach()

# Debian's python3 looks in /usr/lib/python3/dist-packages for the system's prefix and in
# PREFIX/lib/python3.X/dist-packages for any other (/usr/local: the default).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_python_dir lib/python3/dist-packages)
else()
  set(default_python_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(CONI_PYTHON_INSTALL_DIR ${default_python_dir} CACHE STRING "where cmake --install puts the Python package coni, under the prefix")
install(TARGETS coni_python LIBRARY DESTINATION ${CONI_PYTHON_INSTALL_DIR}/coni)
foreach(file ${package_files})
  install(FILES coni/${file} DESTINATION ${CONI_PYTHON_INSTALL_DIR}/coni)
endforeach()
