#pragma once
// Private to estimation/: the covariance kernels' vector type and their two builds, as mpc's
// hot kernels are built (coni/mpc/kernel_isa.hpp): for AVX2 and FMA and for the baseline
// x86-64, the variant mpc::kernelIsa() names taken at each call. Off x86-64 GCC, or in a
// build already tuned with -march, there is one variant.
#include <cstring>

#include "coni/mpc/kernel_isa.hpp"

#define CONI_EST_INLINE inline __attribute__((always_inline))

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define CONI_EST_VARIANTS(result, name, parameters, arguments)                                        \
  __attribute__((target("avx2,fma"), noinline)) result name##Avx2Fma parameters { return name##Body arguments; } \
  __attribute__((noinline)) result name##Baseline parameters { return name##Body arguments; }                  \
  result name parameters {                                                                                      \
    if (::coni::mpc::kernelIsa() == ::coni::mpc::KernelIsa::kAvx2Fma) return name##Avx2Fma arguments;          \
    return name##Baseline arguments;                                                                           \
  }
#else
#define CONI_EST_VARIANTS(result, name, parameters, arguments) \
  result name parameters { return name##Body arguments; }
#endif

namespace coni::estimation::kernels {

// Four doubles: one AVX register in the AVX2 variant, two SSE2 registers in the baseline.
// Loads and stores go through memcpy: any alignment.
typedef double v4 __attribute__((vector_size(32)));

CONI_EST_INLINE v4 load(const double* p) {
  v4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// Three doubles and a zero: the last rows (12-14) of a 15-row column, which a whole vector
// would read past.
CONI_EST_INLINE v4 loadTail(const double* p) {
  v4 v = {0.0, 0.0, 0.0, 0.0};
  std::memcpy(&v, p, 3 * sizeof(double));
  return v;
}
CONI_EST_INLINE void store(double* p, v4 v) { std::memcpy(p, &v, sizeof v); }
CONI_EST_INLINE void storeTail(double* p, v4 v) { std::memcpy(p, &v, 3 * sizeof(double)); }
CONI_EST_INLINE v4 broadcast(double a) { return v4{a, a, a, a}; }

// A 15-row column as four vectors (rows 0-3, 4-7, 8-11, 12-14 and a zero).
CONI_EST_INLINE void loadColumn(const double* c, v4* v) {
  v[0] = load(c);
  v[1] = load(c + 4);
  v[2] = load(c + 8);
  v[3] = loadTail(c + 12);
}

}  // namespace coni::estimation::kernels
