// Knee angle references on θ (spec §4). All values in radians and seconds.
// Real-time safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "kneectl/parameters.hpp"

namespace kneectl {

enum class ReferenceType : std::uint8_t {
  ramp_hold,  // 0 → target linearly over ramp_s, then held (the paper's)
  ramp,       // slope · t, capped at target (the paper's r = 6t)
  sine,       // offset + amplitude · sin(2π f t)
};

template <typename Scalar>
struct ReferenceConfig {
  ReferenceType type = ReferenceType::ramp_hold;
  Scalar target_rad = std::numbers::pi_v<Scalar> / Scalar(3);  // ramp_hold, ramp
  Scalar ramp_s = Scalar(5);                                    // ramp_hold
  Scalar slope_rad_s = Scalar(0);                               // ramp
  Scalar offset_rad = Scalar(0);                                // sine
  Scalar amplitude_rad = Scalar(0);                             // sine
  Scalar frequency_hz = Scalar(0);                              // sine

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    switch (type) {
      case ReferenceType::ramp_hold:
        if (!detail::finite(target_rad)) return {"target_deg", "a finite number"};
        if (!(detail::finite(ramp_s) && ramp_s >= Scalar(0))) return {"ramp_s", "a finite number >= 0"};
        break;
      case ReferenceType::ramp:
        if (!detail::finite(target_rad)) return {"target_deg", "a finite number"};
        if (!detail::finite(slope_rad_s)) return {"slope_deg_s", "a finite number"};
        break;
      case ReferenceType::sine:
        if (!detail::finite(offset_rad)) return {"offset_deg", "a finite number"};
        if (!detail::finite(amplitude_rad)) return {"amplitude_deg", "a finite number"};
        if (!(detail::finite(frequency_hz) && frequency_hz >= Scalar(0)))
          return {"frequency_hz", "a finite number >= 0"};
        break;
    }
    return {};
  }
};

template <typename Scalar>
[[nodiscard]] inline Scalar reference_rad(const ReferenceConfig<Scalar>& r, Scalar t_s) noexcept {
  switch (r.type) {
    case ReferenceType::ramp_hold:
      if (!(r.ramp_s > Scalar(0)) || t_s >= r.ramp_s) return r.target_rad;  // a zero ramp is a step
      return r.target_rad * (t_s / r.ramp_s);
    case ReferenceType::ramp: {
      const Scalar value = r.slope_rad_s * t_s;
      return r.slope_rad_s >= Scalar(0) ? std::min(value, r.target_rad) : std::max(value, r.target_rad);
    }
    case ReferenceType::sine:
      return r.offset_rad +
             r.amplitude_rad * std::sin(Scalar(2) * std::numbers::pi_v<Scalar> * r.frequency_hz * t_s);
  }
  return Scalar(0);
}

}  // namespace kneectl
