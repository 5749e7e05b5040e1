// The x86-64 baseline kernel (SSE2, two double lanes): every x86-64 CPU runs it.
#include "sim/batch_kernel.hpp"

namespace kneectl::batch {

const PlantKernel& sse2_kernel() noexcept {
  using K = Kernel<xsimd::sse2>;
  static constexpr PlantKernel kernel{"sse2", K::W, &K::prime, &K::advance};
  return kernel;
}

}  // namespace kneectl::batch
