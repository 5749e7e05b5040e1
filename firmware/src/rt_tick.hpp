// The timer-driven control tick (docs/firmware.md): SysTick at the
// controller's rate runs one kneectl_tick_sample() per period between the HAL's
// sensor read and actuator writes, kicks the watchdog when the tick has
// completed, and keeps the deadline accounting. Written against hal.h only.
#pragma once

#include <cstdint>

#include "kneectl/kneectl.h"

namespace kneectl_fw::rt {

// Durations are in kneectl_hal_cycles() counts (40 ns on mps2-an386); the
// measurement's own cost (two reads of the counter, `calibration`) is
// subtracted from every figure.
struct Duration {
  std::uint32_t max = 0;
  std::uint32_t max_tick = 0;  // the tick that took `max`
  std::uint64_t sum = 0;
  void add(std::uint32_t d, std::uint32_t tick) noexcept {
    sum += d;
    if (d > max) {
      max = d;
      max_tick = tick;
    }
  }
};

struct Stats {
  std::uint32_t ticks = 0;         // completed ticks
  std::uint32_t overruns = 0;      // ticks that ended after the next tick's release
  std::uint32_t missed_ticks = 0;  // releases never served (a tick longer than two periods), reported to the controller
  std::uint32_t calibration = 0;   // counts of an empty measurement (subtracted)
  std::uint32_t period = 0;        // counts per tick
  Duration isr;                    // SysTick handler: first instruction to the end of the accounting
  Duration controller;             // kneectl_tick_sample() alone
  Duration supervisor;             // measurement build only: the supervisor alone (supervisor_probe.cpp)
  std::uint32_t faults_reported = 0;
};

// Initialises the controller from params and options (kneectl_init_with_options()), enables the outputs, starts the
// watchdog (three periods) and SysTick. Returns KNEECTL_OK, the
// kneectl_init_with_options() error, or KNEECTL_ERROR_INVALID_PARAMS when rate_hz does not divide the
// counter clock into a whole SysTick period. On error nothing is started and
// the outputs stay disabled. run_ticks > 0: stop after that many ticks (test
// builds), outputs disabled and the watchdog stopped at the end.
kneectl_error start(const kneectl_params& params, const kneectl_options& options, std::uint32_t run_ticks) noexcept;

[[nodiscard]] bool done() noexcept;
[[nodiscard]] const Stats& stats() noexcept;
// The last tick's command (the test bench's recorder reads it between ticks).
[[nodiscard]] const kneectl_command& last_command() noexcept;

}  // namespace kneectl_fw::rt
