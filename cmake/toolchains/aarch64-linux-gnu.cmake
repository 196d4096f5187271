# Cross build for 64-bit ARM Linux with Debian's cross compilers and arm64 multiarch
# libraries (scripts/setup --cross aarch64 installs them); the tests run under qemu-user.
# Used by scripts/cross-test with CONI_CONTROLLER_ONLY (docs/testing.md).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# The cross C library lives in /usr/aarch64-linux-gnu; the multiarch packages (yaml-cpp's
# library, GoogleTest) in /usr/lib/aarch64-linux-gnu, which CMake searches by the library
# architecture above. Programs (pkg-config, node) are the build machine's own.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# yaml-cpp: the target's library with the build machine's headers (cmake/cross/yaml-cpp says why).
set(yaml-cpp_DIR ${CMAKE_CURRENT_LIST_DIR}/../cross/yaml-cpp)
# Never the build machine's own libraries: a host library linked into an ARM binary fails
# only at link time, with a message that does not name the cause.
list(APPEND CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu)

# ctest (and gtest_discover_tests) run every test program through qemu-user, which finds
# the ARM dynamic loader and C library under -L.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)

# GCC contracts a * b + c into one fused multiply-add by default on aarch64 (C++ keeps
# -ffp-contract=fast even in ISO mode; at -O2 `fmadd` appears wherever a product meets a sum),
# which rounds once instead of twice. The x86-64 baseline variant has no FMA, so the two
# builds would differ in round-off everywhere and scripts/cross-test's comparison of the
# kernels could not tell a real difference from a fused one. Off, both evaluate the same
# IEEE operations in the same order.
set(CMAKE_C_FLAGS_INIT "-ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "-ffp-contract=off")
