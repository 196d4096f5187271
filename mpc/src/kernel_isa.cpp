#include "coni/mpc/kernel_isa.hpp"

#include "small_kernels.hpp"

namespace coni::mpc {
namespace kernels {
namespace {

#if defined(__AVX2__) && defined(__FMA__)
constexpr bool kBuiltForAvx2Fma = true;  // a tuned build (CONI_NATIVE): its one variant
#else
constexpr bool kBuiltForAvx2Fma = false;
#endif

bool avx2FmaAvailable() {
#if CONI_KERNEL_DISPATCH
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return kBuiltForAvx2Fma;
#endif
}

const bool avx2_fma_available = avx2FmaAvailable();

}  // namespace

bool use_avx2_fma = avx2_fma_available;  // after avx2_fma_available: one translation unit, in order

}  // namespace kernels

KernelIsa kernelIsa() { return kernels::use_avx2_fma ? KernelIsa::kAvx2Fma : KernelIsa::kBaseline; }

const char* kernelIsaName(KernelIsa isa) { return isa == KernelIsa::kAvx2Fma ? "avx2+fma" : "baseline"; }

bool kernelIsaAvailable(KernelIsa isa) {
  if (isa == KernelIsa::kAvx2Fma) return kernels::avx2_fma_available;
  return CONI_KERNEL_DISPATCH || !kernels::kBuiltForAvx2Fma;
}

bool setKernelIsa(KernelIsa isa) {
  if (!kernelIsaAvailable(isa)) return false;
  kernels::use_avx2_fma = isa == KernelIsa::kAvx2Fma;
  return true;
}

}  // namespace coni::mpc
