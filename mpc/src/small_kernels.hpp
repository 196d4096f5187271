#pragma once
// Private to mpc/: fixed-size loops for the hot kernels (RK4 sensitivities, the Riccati
// recursion), written so that GCC vectorises them, and their runtime dispatch
// (coni/mpc/kernel_isa.hpp, docs/performance.md).
//
// CONI_KERNEL_VARIANTS(name, (parameters), (arguments)) defines `name`, which runs the
// always-inlined body name##Body built twice: for AVX2 and FMA, and for the baseline, the
// one taken chosen once at start. The helpers below are always inlined too, so that each
// variant gets its own vector code. Off x86-64 GCC, or in a build already tuned with
// -march, there is one variant.
#include <cstring>

#include "coni/mpc/kernel_isa.hpp"

#define CONI_INLINE inline __attribute__((always_inline))
// A lambda inside a kernel body, after its parameters: always inlined too. One that GCC kept
// out of line would be built for the baseline whatever the variant calling it, and would
// round as the baseline does; with this, that is a compile error instead.
#define CONI_INLINE_LAMBDA __attribute__((always_inline))

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__) && !defined(CONI_NO_DISPATCH)
#define CONI_KERNEL_DISPATCH 1
#define CONI_KERNEL_VARIANTS(name, parameters, arguments)                                  \
  __attribute__((target("avx2,fma"), noinline)) void name##Avx2Fma parameters { name##Body arguments; } \
  __attribute__((noinline)) void name##Baseline parameters { name##Body arguments; }                  \
  CONI_INLINE void name parameters {                                                                  \
    if (::coni::mpc::kernels::avx2Fma()) name##Avx2Fma arguments;                                    \
    else name##Baseline arguments;                                                                    \
  }
// The same for a body templated on the variant (name##Body<true> is the AVX2 one), where
// the best code differs between them (the lane shuffles: see transpose4).
#define CONI_KERNEL_VARIANTS_ISA(name, parameters, arguments)                                    \
  __attribute__((target("avx2,fma"), noinline)) void name##Avx2Fma parameters { name##Body<true> arguments; } \
  __attribute__((noinline)) void name##Baseline parameters { name##Body<false> arguments; }                  \
  CONI_INLINE void name parameters {                                                                          \
    if (::coni::mpc::kernels::avx2Fma()) name##Avx2Fma arguments;                                            \
    else name##Baseline arguments;                                                                            \
  }
#else
#define CONI_KERNEL_DISPATCH 0
#define CONI_KERNEL_VARIANTS(name, parameters, arguments) \
  CONI_INLINE void name parameters { name##Body arguments; }
#if defined(__AVX__)
#define CONI_KERNEL_VARIANTS_ISA(name, parameters, arguments) \
  CONI_INLINE void name parameters { name##Body<true> arguments; }
#else
#define CONI_KERNEL_VARIANTS_ISA(name, parameters, arguments) \
  CONI_INLINE void name parameters { name##Body<false> arguments; }
#endif
#endif

namespace coni::mpc::kernels {

extern bool use_avx2_fma;  // set once at start (kernel_isa.cpp)
CONI_INLINE bool avx2Fma() { return use_avx2_fma; }

// Four doubles: one AVX register in the AVX2 variant, two SSE2 registers in the baseline
// (GCC splits it). Loads and stores go through memcpy: any alignment.
typedef double v4 __attribute__((vector_size(32)));

CONI_INLINE v4 load(const double* p) {
  v4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
CONI_INLINE void store(double* p, v4 v) { std::memcpy(p, &v, sizeof v); }
CONI_INLINE v4 broadcast(double a) { return v4{a, a, a, a}; }

// acc[0, V) += sum_{i<n} c[i cs] x[i xs + (0, 4V)].
template <int V, int n>
CONI_INLINE void accumulate(v4* acc, const double* c, int cs, const double* x, int xs) {
#pragma GCC unroll 16
  for (int i = 0; i < n; ++i) {
    const v4 a = broadcast(c[i * cs]);
    for (int v = 0; v < V; ++v) acc[v] += a * load(x + i * xs + 4 * v);
  }
}

// Lanes of two vectors (indices 0-3 the first's, 4-7 the second's).
#define CONI_SHUFFLE(a, b, i, j, k, l) __builtin_shufflevector(a, b, i, j, k, l)

// The 4 x 4 block r (one row a vector) transposed, in registers: for AVX2 only. The
// baseline holds four doubles in two SSE2 registers, and GCC lowers such shuffles into
// scalar stores and a wider load that then waits for them (no store-to-load forwarding):
// there, gather each row's vector from memory instead.
template <bool kAvx>
CONI_INLINE void transpose4(v4& r0, v4& r1, v4& r2, v4& r3) {
  static_assert(kAvx);
  const v4 t0 = CONI_SHUFFLE(r0, r1, 0, 4, 2, 6), t1 = CONI_SHUFFLE(r0, r1, 1, 5, 3, 7);
  const v4 t2 = CONI_SHUFFLE(r2, r3, 0, 4, 2, 6), t3 = CONI_SHUFFLE(r2, r3, 1, 5, 3, 7);
  r0 = CONI_SHUFFLE(t0, t2, 0, 1, 4, 5);
  r1 = CONI_SHUFFLE(t1, t3, 0, 1, 4, 5);
  r2 = CONI_SHUFFLE(t0, t2, 2, 3, 6, 7);
  r3 = CONI_SHUFFLE(t1, t3, 2, 3, 6, 7);
}

// The same pointer, hidden from the optimiser: loads through it are made where they are
// used (GCC otherwise hoists the broadcasts of a fully unrolled product, more than there
// are registers, and spills them).
template <class T>
CONI_INLINE T* opaque(T* p) {
  asm("" : "+r"(p));
  return p;
}

// e_lane: 1 in one lane, 0 elsewhere.
CONI_INLINE v4 unit(int lane) {
  alignas(32) static constexpr double kUnits[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  return load(kUnits[lane]);
}

// out[0, 4V) = (init ? init : 0) + sum_{i<n} c[i cs] x[i xs + (0, 4V)], in registers.
template <int V, int n>
CONI_INLINE void combination(double* out, const double* init, const double* c, int cs, const double* x, int xs) {
  v4 acc[V];
  for (int v = 0; v < V; ++v) acc[v] = init ? load(init + 4 * v) : broadcast(0.0);
#pragma GCC unroll 16
  for (int i = 0; i < n; ++i) {
    const v4 a = broadcast(c[i * cs]);
    for (int v = 0; v < V; ++v) acc[v] += a * load(x + i * xs + 4 * v);
  }
  for (int v = 0; v < V; ++v) store(out + 4 * v, acc[v]);
}

template <int n>
CONI_INLINE void copy(double* __restrict y, const double* __restrict x) {
  std::memcpy(y, x, n * sizeof(double));
}
template <int n>
CONI_INLINE void zero(double* y) {
  std::memset(y, 0, n * sizeof(double));
}

}  // namespace coni::mpc::kernels
