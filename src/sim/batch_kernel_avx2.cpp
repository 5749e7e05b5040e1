// The AVX2 kernel (four double lanes), compiled with -mavx2 and without FMA
// (no -mfma, and -ffp-contract=off), so each lane rounds exactly as in the
// SSE2 kernel: tests/core/batch_sim_test.cpp checks the two bit for bit.
// Only called after a run-time check of the CPU (batch_dispatch.cpp); built
// in optimised builds only (src/CMakeLists.txt).
//
// The file uses no Eigen type; Eigen (through plant.hpp) is configured as in
// the baseline files so that nothing it declares differs between the two.
// Everything this object may emit for the linker to choose is an xsimd::avx2
// instantiation or local to the file: the ctest batch_avx2_symbols checks its
// weak symbols, so no inline function compiled with AVX2 can stand in for
// one that SSE2-only code calls.
// xsimd's scalar helpers of the sine's argument reduction are inline
// functions of no architecture; here they are renamed, so this file's AVX2
// copies are its own.
#define __kernel_rem_pio2 kneectl_avx2_kernel_rem_pio2
#define __ieee754_rem_pio2 kneectl_avx2_ieee754_rem_pio2
#define EIGEN_DONT_VECTORIZE 1
#define EIGEN_MAX_ALIGN_BYTES 16
#define EIGEN_MAX_STATIC_ALIGN_BYTES 16
#include "sim/batch_kernel.hpp"

namespace kneectl::batch {

const PlantKernel* avx2_kernel() noexcept {
  using K = Kernel<xsimd::avx2>;
  static constexpr PlantKernel kernel{"avx2", K::W, &K::prime, &K::advance};
  return &kernel;
}

}  // namespace kneectl::batch
