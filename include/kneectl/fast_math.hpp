// exp, sin and cos for the firmware-grade fatigue estimator (issue 24;
// fatigue_estimator_fast.hpp): small, branch-light, no errno, no table, no
// libm. newlib's expf sets errno, which links its 1 KB reentrancy structure
// into an image whose static RAM budget is 2 KiB; its sinf/cosf reduce
// arguments of any size (Payne–Hanek) at a cost the tick has no room for.
//
// Accuracy, for float (tests/core/fast_math_test.cpp checks it against
// std::exp/std::sin/std::cos in double over the ranges below):
//   fast_exp:  relative error <= 4e-7 for x in [-87, 88] (about 3 ulp): a
//              Cody–Waite reduction x = k ln2 + r, |r| <= ln2/2, then the
//              degree-7 Taylor polynomial of e^r (its truncation error is
//              r^8/8! <= 5.3e-9, the rest is float rounding in Horner's
//              scheme), times 2^k built in the exponent bits. Above 88.72
//              it returns +inf (std::exp is still finite up to 88.7228),
//              below -87.33 0 (std::exp gives subnormals down to -103.9):
//              no subnormals, no errno; NaN stays NaN.
//   fast_sincos: absolute error <= 3e-7 for |x| <= 400 rad: x = k π/2 + r,
//              |r| <= π/4 (π/2 in two parts, the first with 8 significant
//              bits so k·hi is exact for |k| < 65536), then the Taylor
//              polynomials of sin to r^9 and of cos to r^8 (truncation
//              r^11/11! <= 1.8e-9 and r^10/10! <= 2.5e-8), swapped and signed by k's quadrant.
//              Beyond 1e5 rad (an estimate that has left any knee) both are
//              NaN, so the estimator's finite() check reports it.
// For double the standard functions are used: the host's double runs are
// the oracle, and nothing in the firmware is double.
// Real-time safe: noexcept, no allocation, constant time.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace kneectl::fast_math {

// e^x with the accuracy stated above.
template <typename Scalar>
[[nodiscard, gnu::always_inline]] inline Scalar exp(Scalar x) noexcept {
  if constexpr (!std::is_same_v<Scalar, float>) {
    return std::exp(x);
  } else {
    if (!(x < 88.72f)) return x != x ? x : std::numeric_limits<float>::infinity();  // NaN stays NaN
    if (!(x > -87.33f)) return 0.0f;
    constexpr float kLog2e = 1.44269504088896341f;
    constexpr float kLn2Hi = 0.693145751953125f;      // 0x3f317200: k·kLn2Hi is exact for |k| < 256
    constexpr float kLn2Lo = 1.42860682028622680e-6f;  // ln 2 − kLn2Hi
    const float kf = static_cast<float>(static_cast<std::int32_t>(x * kLog2e + (x < 0.0f ? -0.5f : 0.5f)));
    const float r = (x - kf * kLn2Hi) - kf * kLn2Lo;
    const float p =
        1.0f + r * (1.0f + r * (0.5f + r * (1.0f / 6.0f + r * (1.0f / 24.0f + r * (1.0f / 120.0f +
                                                                                   r * (1.0f / 720.0f +
                                                                                        r * (1.0f / 5040.0f)))))));
    // 2^k for k in [-126, 128]: split it in two factors so k = 128 (x near
    // 88.7, where p < 1) does not overflow the exponent field.
    const std::int32_t k = static_cast<std::int32_t>(kf);
    const std::int32_t k1 = k / 2;
    const std::int32_t k2 = k - k1;
    const float s1 = std::bit_cast<float>(static_cast<std::uint32_t>(k1 + 127) << 23);
    const float s2 = std::bit_cast<float>(static_cast<std::uint32_t>(k2 + 127) << 23);
    return (p * s1) * s2;
  }
}

template <typename Scalar>
struct SinCos {
  Scalar sin;
  Scalar cos;
};

// sin x and cos x together (they share the reduction), accuracy as above.
template <typename Scalar>
[[nodiscard, gnu::always_inline]] inline SinCos<Scalar> sincos(Scalar x) noexcept {
  if constexpr (!std::is_same_v<Scalar, float>) {
    return {std::sin(x), std::cos(x)};
  } else {
    if (!(std::fabs(x) <= 1e5f)) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      return {nan, nan};
    }
    constexpr float kTwoOverPi = 0.636619772367581343f;
    constexpr float kPiOver2Hi = 1.5703125f;             // 0x3fc90000: 8 significant bits
    constexpr float kPiOver2Lo = 4.83826794896558e-4f;   // π/2 − kPiOver2Hi
    const std::int32_t k = static_cast<std::int32_t>(x * kTwoOverPi + (x < 0.0f ? -0.5f : 0.5f));
    const float kf = static_cast<float>(k);
    const float r = (x - kf * kPiOver2Hi) - kf * kPiOver2Lo;
    const float r2 = r * r;
    const float s =
        r + r * r2 * (-1.0f / 6.0f + r2 * (1.0f / 120.0f + r2 * (-1.0f / 5040.0f + r2 * (1.0f / 362880.0f))));
    const float c =
        1.0f + r2 * (-0.5f + r2 * (1.0f / 24.0f + r2 * (-1.0f / 720.0f + r2 * (1.0f / 40320.0f))));
    switch (static_cast<std::uint32_t>(k) & 3u) {  // the quadrant (two's complement: k mod 4)
      case 0u: return {s, c};
      case 1u: return {c, -s};
      case 2u: return {-s, -c};
      default: return {-c, s};
    }
  }
}

}  // namespace kneectl::fast_math
