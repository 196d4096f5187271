// The reference reader (coni::readReference): any bytes give a Reference or an InputError;
// what it reads, written again (formatReference), reads back to the same text.
#include <cstdio>

#include "coni/common/error.hpp"
#include "coni/common/reference.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  coni::Reference reference;
  try {
    reference = coni::readReference(coni::fuzz::asFile(data, size));
  } catch (const coni::InputError&) {
    return 0;
  }
  const std::string written = coni::formatReference(reference);
  try {
    if (coni::formatReference(coni::parseReference(written, "written")) != written)
      coni::fuzz::fail("a written reference reads back different");
  } catch (const coni::InputError& error) {
    std::fprintf(stderr, "%s\n", error.what());
    coni::fuzz::fail("a written reference is refused by the reader");
  }
  return 0;
}
