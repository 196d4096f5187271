# yaml-cpp for a cross build (the toolchain files of cmake/toolchains/ point yaml-cpp_DIR here).
# Debian's libyaml-cpp-dev is not Multi-Arch: same, so the target's development package cannot
# be installed beside the build machine's (installing one removes the other). Its headers are
# the same for every architecture and Debian's cross compilers search /usr/include after their
# own, so the cross build takes the build machine's headers and links the target's shared
# library, libyaml-cpp0.7:ARCH (Multi-Arch: same), by its file.
set(coni_yaml_cpp_library /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libyaml-cpp.so.0.7)
if(NOT EXISTS ${coni_yaml_cpp_library} OR NOT EXISTS /usr/include/yaml-cpp/yaml.h)
  set(yaml-cpp_FOUND FALSE)
  set(yaml-cpp_NOT_FOUND_MESSAGE "needs ${coni_yaml_cpp_library} (libyaml-cpp0.7 of the target) and /usr/include/yaml-cpp (libyaml-cpp-dev): scripts/setup --cross installs both")
  return()
endif()
if(NOT TARGET yaml-cpp)
  add_library(yaml-cpp SHARED IMPORTED)
  set_target_properties(yaml-cpp PROPERTIES IMPORTED_LOCATION ${coni_yaml_cpp_library})
endif()
set(yaml-cpp_FOUND TRUE)
