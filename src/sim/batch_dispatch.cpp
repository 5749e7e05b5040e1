// Which plant kernel runs (docs/performance.md, "SIMD baseline"): the build's
// baseline is plain x86-64 (SSE2), which any x86-64 CPU runs; the AVX2
// kernel, when built in, is picked at run time only on a CPU that has AVX2.
// Both give the same bits in every lane, so the choice changes the speed and
// never a row.
#include <cstdlib>
#include <cstring>

#include "sim/batch_lanes.hpp"

namespace kneectl::batch {

#if !defined(KNEECTL_HAVE_AVX2_KERNEL)
const PlantKernel* avx2_kernel() noexcept { return nullptr; }
#endif

namespace {
// The compiler's CPU check (it also asks the OS whether it saves the AVX state).
bool cpu_has_avx2() noexcept {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}
}  // namespace

const PlantKernel& default_kernel() noexcept {
  static const PlantKernel& chosen = [] () -> const PlantKernel& {
    const char* forced = std::getenv("KNEECTL_SIMD");
    const bool baseline_only = forced != nullptr && std::strcmp(forced, "sse2") == 0;
    const PlantKernel* avx2 = avx2_kernel();
    if (!baseline_only && avx2 != nullptr && cpu_has_avx2()) return *avx2;
    return sse2_kernel();
  }();
  return chosen;
}

}  // namespace kneectl::batch
