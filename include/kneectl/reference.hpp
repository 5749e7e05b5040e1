// Knee angle references on θ (spec §4). All values in radians and seconds.
// Real-time safe.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>

#include "kneectl/parameters.hpp"

namespace kneectl {

enum class ReferenceType : std::uint8_t {
  ramp_hold,  // 0 → target linearly over ramp_s, then held (the paper's)
  ramp,       // slope · t, capped at target (the paper's r = 6t)
  sine,       // offset + amplitude · sin(2π f t)
  table,      // time–angle points, linear in between, held before the first and after the last
};

// The points of a `table` reference: tick k_i (at the controller's rate) and
// angle, k_i strictly increasing. Fixed capacity, no heap; the caller owns it
// (a static in firmware, the Scenario in simulation) and the ReferenceConfig
// points at it, so the controller's own size does not grow with the table.
// Times are ticks so that a tick's place in the table is found by integer
// comparisons, exact over any session length (CONTRIBUTING.md §5).
template <typename Scalar>
struct ReferenceTable {
  static constexpr std::size_t kCapacity = 1024;
  static constexpr std::uint64_t kMaxSegmentTicks = std::uint64_t{1} << 24;  // exact in float
  std::array<std::uint64_t, kCapacity> tick{};
  std::array<Scalar, kCapacity> angle_rad{};
  std::size_t count = 0;

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    // One message for every table problem (firmware flash); the loader names the line.
    bool ok = count >= 1 && count <= kCapacity;
    for (std::size_t i = 0; ok && i < count; ++i)
      ok = detail::finite(angle_rad[i]) && (i == 0 || (tick[i] > tick[i - 1] && tick[i] - tick[i - 1] <= kMaxSegmentTicks));
    if (!ok) return {"table_file", "a valid table (docs/config.md)"};
    return {};
  }

  // Linear interpolation at tick k; bounded: a binary search over at most kCapacity points.
  [[nodiscard]] constexpr Scalar at(std::uint64_t k) const noexcept {
    if (k <= tick[0]) return angle_rad[0];
    if (k >= tick[count - 1]) return angle_rad[count - 1];
    std::size_t lo = 0, hi = count - 1;  // tick[lo] < k < tick[hi]
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      (tick[mid] <= k ? lo : hi) = mid;
    }
    // Both differences are tick counts within one segment (<= 2^24, checked
    // by validate()), exact in Scalar; 32-bit, so no 64-bit conversion call.
    const Scalar f = static_cast<Scalar>(static_cast<std::uint32_t>(k - tick[lo])) /
                     static_cast<Scalar>(static_cast<std::uint32_t>(tick[hi] - tick[lo]));
    return angle_rad[lo] + (angle_rad[hi] - angle_rad[lo]) * f;
  }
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
  const ReferenceTable<Scalar>* table = nullptr;                // table: not owned, outlives the controller

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    switch (type) {
      case ReferenceType::ramp_hold:
        if (!detail::finite(target_rad)) return {"target_rad", "a finite number"};
        if (!(detail::finite(ramp_s) && ramp_s >= Scalar(0))) return {"ramp_s", "a finite number >= 0"};
        break;
      case ReferenceType::ramp:
        if (!detail::finite(target_rad)) return {"target_rad", "a finite number"};
        if (!detail::finite(slope_rad_s)) return {"slope_rad_s", "a finite number"};
        break;
      case ReferenceType::sine:
        if (!detail::finite(offset_rad)) return {"offset_rad", "a finite number"};
        if (!detail::finite(amplitude_rad)) return {"amplitude_rad", "a finite number"};
        if (!(detail::finite(frequency_hz) && frequency_hz >= Scalar(0)))
          return {"frequency_hz", "a finite number >= 0"};
        break;
      case ReferenceType::table:
        if (table == nullptr) return {"table_file", "a valid table (docs/config.md)"};
        return table->validate();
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
    case ReferenceType::table: break;  // by tick: reference_at_tick
  }
  return Scalar(0);
}

// The reference at tick k, t_k = k / rate (spec §1), with time taken from the
// integer tick so that long sessions stay exact:
// - table: the tick's segment by integer comparison (ReferenceTable::at).
// - double: t = double(k) / rate, one correctly rounded division of exact
//   operands (k < 2^53), the form the answer files were made with.
// - float: float(k) drops whole ticks above 2^24 (46.6 h at 100 Hz) and t in
//   float is coarse to ~1 ms after 3 h. Ramps are held by then and compare
//   monotonically, so they keep t = float(k) / rate (the same bits as before
//   for every tick below 2^24); a sine whose period is a whole number P of
//   ticks takes its phase from k mod P, exact for any k.
template <typename Scalar>
[[nodiscard]] inline Scalar reference_at_tick(const ReferenceConfig<Scalar>& r, std::uint64_t k, Scalar rate_hz) noexcept {
  if (r.type == ReferenceType::table) return r.table->at(k);
  if constexpr (std::numeric_limits<Scalar>::digits < std::numeric_limits<double>::digits) {
    if (r.type == ReferenceType::sine && r.frequency_hz > Scalar(0)) {
      const Scalar period_ticks = rate_hz / r.frequency_hz;
      if (period_ticks >= Scalar(1) && period_ticks < Scalar(16777216)) {
        // Through uint32: float -> uint64 is a soft-double call on Cortex-M.
        const auto whole = static_cast<std::uint32_t>(period_ticks + Scalar(0.5));
        if (std::abs(period_ticks - static_cast<Scalar>(whole)) <= Scalar(1e-4) * period_ticks) k %= whole;
      }
    }
  }
  return reference_rad(r, static_cast<Scalar>(k) / rate_hz);
}

}  // namespace kneectl
