#pragma once
// Which instruction set the controller's hot kernels (RK4 sensitivities, Riccati recursion)
// run on. The default x86-64 build carries two variants, x86-64-v3 (AVX2 and FMA) and the
// baseline, and picks the first the CPU supports when the program starts; the results
// agree to round-off (tests/test_fast_kernels.cpp). -DCONI_NATIVE=ON builds one variant, and
// so does every other target (aarch64: the portable code, named "baseline", no x86 flags;
// scripts/cross-test compares it with x86-64's baseline).
namespace coni::mpc {

enum class KernelIsa { kBaseline, kAvx2Fma };

KernelIsa kernelIsa();
const char* kernelIsaName(KernelIsa isa);  // "baseline", "avx2+fma"
bool kernelIsaAvailable(KernelIsa isa);    // built in, and supported by this CPU
// Pins the variant (tests, benchmarks); returns false, changing nothing, if unavailable.
// Not thread-safe: call it before controllers run.
bool setKernelIsa(KernelIsa isa);

}  // namespace coni::mpc
