// The open-loop scheduler's table (controller.scheduler.type: open_loop,
// issue 21): a designed sequence of stimulation currents and motor torques,
// e.g. the identification protocol of docs/identification.md. No loop runs:
// each row's current and torque hold from its tick until the next row's (the
// last row to the end; before the first row both are 0), and the safety
// supervisor bounds them like any loop's output. Fixed capacity, no heap; the
// caller owns the table (the Scenario in simulation; ClosedLoopConfig points
// at it) and hands each tick's row to HybridController::tick_open_loop, so the
// controller's size (C API storage) does not grow. Real-time safe.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kneectl/parameters.hpp"

namespace kneectl {

template <typename Scalar>
struct OpenLoopTable {
  static constexpr std::size_t kCapacity = 4096;
  std::array<std::uint64_t, kCapacity> tick{};
  std::array<Scalar, kCapacity> current_mA{};
  std::array<Scalar, kCapacity> motor_torque_Nm{};
  std::size_t count = 0;

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    // One message for every table problem; the loader names the line.
    bool ok = count >= 1 && count <= kCapacity;
    for (std::size_t i = 0; ok && i < count; ++i)
      ok = std::isfinite(current_mA[i]) && current_mA[i] >= Scalar(0) && std::isfinite(motor_torque_Nm[i]) &&
           (i == 0 || tick[i] > tick[i - 1]);
    if (!ok) return {"table_file", "a valid open-loop table (docs/config.md)"};
    return {};
  }

  // The row in force at tick k (zero-order hold), or -1 before the first
  // row. Bounded: a binary search over at most kCapacity rows.
  [[nodiscard]] constexpr std::ptrdiff_t row_at(std::uint64_t k) const noexcept {
    if (count == 0 || k < tick[0]) return -1;
    std::size_t lo = 0, hi = count;  // tick[lo] <= k < tick[hi] (hi = count: past the last)
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      (tick[mid] <= k ? lo : hi) = mid;
    }
    return static_cast<std::ptrdiff_t>(lo);
  }

  [[nodiscard]] constexpr Scalar current_at(std::uint64_t k) const noexcept {
    const std::ptrdiff_t i = row_at(k);
    return i < 0 ? Scalar(0) : current_mA[static_cast<std::size_t>(i)];
  }
  [[nodiscard]] constexpr Scalar torque_at(std::uint64_t k) const noexcept {
    const std::ptrdiff_t i = row_at(k);
    return i < 0 ? Scalar(0) : motor_torque_Nm[static_cast<std::size_t>(i)];
  }
};

// One tick's open-loop commands (HybridController::tick_open_loop).
template <typename Scalar>
struct OpenLoopCommand {
  Scalar motor_torque_Nm = Scalar(0);
  Scalar current_mA = Scalar(0);

  [[nodiscard]] static constexpr OpenLoopCommand at(const OpenLoopTable<Scalar>& t, std::uint64_t k) noexcept {
    return {t.torque_at(k), t.current_at(k)};
  }
};

// The stimulation level that makes eq 4 give `current_mA` (0 at or below
// the threshold: eq 4 switches the stimulator off at u = 0), clamped to
// [0, 1]. The controller uses it with its stimulator model to turn a
// table's current into u; the simulated patient uses it with its own
// stimulator to turn the delivered current into its recruitment.
template <typename Scalar>
[[nodiscard]] constexpr Scalar u_of_current(const StimulatorParams<Scalar>& st, Scalar current_mA) noexcept {
  const Scalar u = (current_mA - st.threshold_current_mA) / (st.saturation_current_mA - st.threshold_current_mA);
  if (!(u > Scalar(0))) return Scalar(0);  // NaN too: no stimulation
  // u = 1 itself takes the linear branch (the same value): with automatic
  // differentiation (knee_fit) a current exactly at I_s then still tells
  // the fit that a larger I_s would recruit less.
  return u <= Scalar(1) ? u : Scalar(1);
}

}  // namespace kneectl
