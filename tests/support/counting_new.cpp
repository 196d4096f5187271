#include "counting_new.hpp"

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

namespace {
std::atomic<long> allocations{0};
}

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace coni::test {

long allocationCount() { return allocations.load(); }

bool counterSeesAllocations() {
  const long probe = allocations.load();
  std::string text(100, 'x');  // beyond the small-string buffer
  volatile char c = text[50];
  (void)c;
  return allocations.load() > probe;
}

}  // namespace coni::test
