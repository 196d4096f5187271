#pragma once
// A config that loads (parsed, validated) is printed as YAML (as `coni sim-config` does);
// that YAML must load again and print the same.
#include <cstdio>

#include "coni/common/config.hpp"
#include "fuzz_input.hpp"

namespace coni::fuzz {

template <class Config>
std::string printed(Config config) {
  YamlConfigWriter writer;
  config.visit(writer);
  return writer.text();
}

template <class Config>
void expectRoundTrip(const Config& config) {
  const std::string written = printed(config);
  Config again;
  try {
    loadConfigText(written, "written", {}, again);
  } catch (const InputError& error) {
    std::fprintf(stderr, "%s\nwritten:\n%s\n", error.what(), written.c_str());
    fail("a printed config is refused by the reader");
  }
  if (printed(again) != written) {
    std::fprintf(stderr, "written:\n%s\nread back and printed:\n%s\n", written.c_str(), printed(again).c_str());
    fail("a printed config reads back different");
  }
}

}  // namespace coni::fuzz
