// Every bit of Command::status, in one place (issue 19): the controller's,
// the supervisor's and the stimulation limiter's. Each bit says what
// happened on this tick only. kneectl.h mirrors them as KNEECTL_STATUS_*
// (checked by static_asserts in src/capi/kneectl_c.cpp) and docs/safety.md
// section 3 says when each is set.
#pragma once

#include <cstdint>

namespace kneectl::status {
// The controller (controller.hpp).
inline constexpr std::uint32_t measurement_not_finite = 1u << 0;  // θ was NaN/inf (a fault)
inline constexpr std::uint32_t output_not_finite = 1u << 1;       // PID output NaN/inf (a fault)
inline constexpr std::uint32_t fes_saturated = 1u << 2;           // FES PID asked for u outside its limits
inline constexpr std::uint32_t mode_changed = 1u << 3;            // this tick switched actuator
// The safety supervisor (safety_supervisor.hpp).
inline constexpr std::uint32_t fault = 1u << 4;                // latched fault: outputs in the safe state
inline constexpr std::uint32_t current_limited = 1u << 5;      // stimulation cut to max_current_mA
inline constexpr std::uint32_t torque_limited = 1u << 6;       // motor torque cut to ±max_torque_Nm
inline constexpr std::uint32_t torque_rate_limited = 1u << 7;  // motor torque slew-limited
inline constexpr std::uint32_t range_limited = 1u << 8;        // a command driving past the range was cut
inline constexpr std::uint32_t sample_repeated = 1u << 9;      // the sample counter did not advance
inline constexpr std::uint32_t ticks_missed = 1u << 10;        // the caller reported missed ticks
// The hand-over (handover.hpp).
inline constexpr std::uint32_t handover = 1u << 11;  // a blend drives both actuators
// The stimulator and its pulse limits (stimulation.hpp).
inline constexpr std::uint32_t degraded = 1u << 12;              // the stimulator failed: the motor holds the knee alone
inline constexpr std::uint32_t pulse_limited = 1u << 13;         // current cut to the charge / density / protocol limit
inline constexpr std::uint32_t current_rate_limited = 1u << 14;  // current rise cut by max_current_rate_mA_s
}  // namespace kneectl::status
