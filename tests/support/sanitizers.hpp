#pragma once
// kUnderSanitizers: this build runs under AddressSanitizer (scripts/sanitizer-build's tree).
// A test that repeats one computation over hundreds of captured or random cases may take every
// few-th case there: the sanitizers look for invalid accesses and undefined behaviour along the
// code's paths, which a share of the cases already takes, at 10 to 20 times the release
// build's cost a case; the release stage checks the arithmetic of every case.

namespace coni::test {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kUnderSanitizers = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kUnderSanitizers = true;
#else
inline constexpr bool kUnderSanitizers = false;
#endif
#else
inline constexpr bool kUnderSanitizers = false;
#endif

// The stride through a test's cases: 1 in the release build, `sanitized` under the sanitizers.
inline constexpr int caseStride(int sanitized) { return kUnderSanitizers ? sanitized : 1; }

}  // namespace coni::test
