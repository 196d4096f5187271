#pragma once
// The fuzzed bytes as a file, so that each target calls the reader's real entry point (which
// opens and reads its path): a memfd, rewritten for every input, named by /proc/self/fd.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <sys/mman.h>
#include <unistd.h>

namespace coni::fuzz {

inline const std::string& asFile(const std::uint8_t* data, std::size_t size) {
  static const int fd = ::memfd_create("coni-fuzz", 0);
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  if (fd < 0 || ::ftruncate(fd, 0) != 0) std::abort();
  std::size_t written = 0;
  while (written < size) {
    const ssize_t n = ::pwrite(fd, data + written, size - written, static_cast<off_t>(written));
    if (n <= 0) std::abort();
    written += static_cast<std::size_t>(n);
  }
  return path;
}

inline std::string asText(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// A property of the code under test does not hold: a finding, reported by libFuzzer.
[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "coni fuzz: %s\n", what);
  std::abort();
}

}  // namespace coni::fuzz
