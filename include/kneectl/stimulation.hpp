// Pulse-level stimulation (issue 22, docs/stimulator.md): what the
// controller's current becomes on a stimulator, the limits that current must
// keep, and what happens when the stimulator fails.
//
// The controller modulates the current only (as in the paper); the pulse's
// shape and rate are fixed by StimulationConfig: a charge-balanced biphasic
// pulse, +I for pulse_width_us, 0 for interphase_us, −I for pulse_width_us,
// repeated at frequency_hz on one channel. The limits (charge per phase, RMS
// current density, the protocol's ranges) are checked by validate() against
// the current cap, and again every tick by StimulationLimiter, which also
// applies the optional current slew limit. Real-time safe: noexcept, no heap.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "kneectl/parameters.hpp"
#include "kneectl/status.hpp"

// KNEECTL_STIMULATION_LIMITS=0 builds the controller without the pulse
// limits and the current slew limit (the firmware, to stay within its flash
// budget): validate() then skips the stimulation: block's limits and refuses
// a slew limit. The C API cannot set the stimulation config, and its
// defaults keep every limit at the 130 mA hard cap (static_assert in
// src/capi/kneectl_c.cpp), so there the per-tick stage could never bind.
#ifndef KNEECTL_STIMULATION_LIMITS
#define KNEECTL_STIMULATION_LIMITS 1
#endif

namespace kneectl {

inline constexpr bool kHasStimulationLimits = KNEECTL_STIMULATION_LIMITS != 0;

// The ScienceMode4 mid-level's ranges (RehaMove3 / P24; docs/stimulator.md).
inline constexpr double kProtocolMaxCurrent_mA = 130.0;   // pyScienceMode's P24 range, 0.5 mA steps
inline constexpr double kProtocolCurrentStep_mA = 0.5;
inline constexpr std::uint16_t kProtocolMinPointTime_us = 10;  // shorter points are lengthened to 10 µs
inline constexpr std::uint16_t kProtocolMaxPointTime_us = 4095;
inline constexpr double kProtocolMinPeriod_ms = 0.5;
inline constexpr double kProtocolMaxPeriod_ms = 16383.0;
inline constexpr std::uint8_t kProtocolChannels = 8;
inline constexpr std::uint8_t kProtocolMaxRampPulses = 15;

// Why the stimulator can no longer be trusted (the driver's or the firmware's
// report). Stable codes: the C API's KNEECTL_STIM_FAULT_* values.
enum class StimulatorFault : std::uint8_t {
  none = 0,
  electrode_error = 1,  // the device reports an electrode off (or timeout / low current)
  link_lost = 2,        // no ack within the bounded wait
  bad_reply = 3,        // a malformed, checksum-failing or out-of-order reply
  device_error = 4,     // an ack with an error result
};

// controller.safety.on_stimulator_fault.
enum class StimulatorFaultPolicy : std::uint8_t {
  motor_takes_over = 0,  // stimulation 0, the motor holds the knee (fail-operational)
  all_off = 1,           // both outputs 0 (the behaviour before issue 22)
};

// One biphasic pulse train: what a stimulator needs for a current command.
template <typename Scalar>
struct BiphasicPulse {
  std::uint8_t channel;   // 1 … 8
  std::uint8_t ramp_pulses;
  Scalar current_mA;      // +I, then −I; 0 = channel off
  Scalar pulse_width_us;  // each phase
  Scalar interphase_us;   // 0 mA between the phases
  Scalar period_ms;       // 1000 / frequency_hz
};

namespace detail {
// √x for x ≥ 0 by Newton's method from above (monotone, so it stops when a
// step no longer decreases): the core stays off libm's sqrt, whose errno
// brings newlib's 1 KB reentrancy structure into the firmware image
// (docs/firmware.md section 8). Used at construction and validation only.
// One out-of-line copy (firmware flash).
template <typename Scalar>
[[nodiscard, gnu::noinline]] constexpr Scalar sqrt_newton(Scalar x) noexcept {
  if (!(x > Scalar(0))) return x == Scalar(0) ? Scalar(0) : std::numeric_limits<Scalar>::quiet_NaN();
  if (!(x < std::numeric_limits<Scalar>::infinity())) return x;
  Scalar y = x > Scalar(1) ? x : Scalar(1);
  for (int i = 0; i < 400; ++i) {
    const Scalar next = (y + x / y) / Scalar(2);
    if (!(next < y)) break;
    y = next;
  }
  return y;
}
}  // namespace detail

// Compact (the firmware's HybridController<float> has a 768 B budget,
// tests/firmware): whole microseconds, as the protocol's points carry them.
template <typename Scalar>
struct StimulationConfig {
  std::uint8_t channel = 1;      // 1 … 8
  std::uint8_t ramp_pulses = 0;  // 0 … 15: the device's own onset ramp (0: the current is the controller's at once)
  std::uint16_t pulse_width_us = 300;
  std::uint16_t interphase_us = 100;
  // controller.safety.on_stimulator_fault (kept here, with the slew limit
  // below, so the safety config does not grow): what a stimulator fault does.
  StimulatorFaultPolicy on_stimulator_fault = StimulatorFaultPolicy::motor_takes_over;
  // 40 Hz: fused quadriceps contractions need about 20–30 Hz and fatigue
  // grows with the rate; 40 Hz is RehaStim2's all-channel maximum and a
  // common choice for knee extension (docs/stimulator.md).
  Scalar frequency_hz = Scalar(40);
  // 40 µC: 130 mA × 300 µs = 39 µC passes, so at the default pulse width no
  // current the protocol allows is cut by it; set it from the electrodes.
  Scalar max_charge_per_phase_uC = Scalar(40);
  Scalar electrode_area_cm2 = Scalar(50);  // a 5 × 10 cm quadriceps electrode
  // 2 mA/cm²: the RMS density above which IEC 60601-2-10 asks for a warning.
  Scalar max_rms_current_density_mA_cm2 = Scalar(2);
  // controller.safety.max_current_rate_mA_s: slew limit on rises of the
  // current; +inf = off. A stop is never rate-limited.
  Scalar max_current_rate_mA_s = std::numeric_limits<Scalar>::infinity();

  [[nodiscard]] constexpr Scalar period_ms() const noexcept { return Scalar(1000) / frequency_hz; }

  // Charge of one phase in µC at `current_mA` (mA · µs = nC).
  [[nodiscard]] constexpr Scalar charge_uC(Scalar current_mA) const noexcept {
    return current_mA * static_cast<Scalar>(pulse_width_us) / Scalar(1000);
  }
  // RMS current density in mA/cm²: I·√(2·PW·f)/area (two phases per period).
  [[nodiscard]] constexpr Scalar rms_density_mA_cm2(Scalar current_mA) const noexcept {
    return current_mA * detail::sqrt_newton(duty()) / electrode_area_cm2;
  }

  // The most current every limit allows: charge, density and the protocol.
  // Out of line: the controller computes it once (firmware flash).
  [[nodiscard, gnu::noinline]] constexpr Scalar max_current_mA() const noexcept {
    const Scalar by_charge = max_charge_per_phase_uC * Scalar(1000) / static_cast<Scalar>(pulse_width_us);
    const Scalar by_density = max_rms_current_density_mA_cm2 * electrode_area_cm2 / detail::sqrt_newton(duty());
    return std::min(std::min(by_charge, by_density), Scalar(kProtocolMaxCurrent_mA));
  }

  // Field names as the stimulation: block's keys. `current_cap_mA` is
  // controller.safety.max_current_mA: a cap that would break a limit is refused.
  [[nodiscard, gnu::noinline]] constexpr ParamError validate(Scalar current_cap_mA) const noexcept {
    if (!(channel >= 1 && channel <= kProtocolChannels)) return {"channel", "an integer in [1, 8]"};
    if (ramp_pulses > kProtocolMaxRampPulses) return {"ramp_pulses", "an integer in [0, 15]"};
    if (!(pulse_width_us >= kProtocolMinPointTime_us && pulse_width_us <= kProtocolMaxPointTime_us))
      return {"pulse_width_us", "a time in [10, 4095] us (the protocol's point time)"};
    if (!(interphase_us >= kProtocolMinPointTime_us && interphase_us <= kProtocolMaxPointTime_us))
      return {"interphase_us", "a time in [10, 4095] us (the protocol's point time)"};
    if (!(detail::positive_finite(frequency_hz) && period_ms() >= Scalar(kProtocolMinPeriod_ms) &&
          period_ms() <= Scalar(kProtocolMaxPeriod_ms)))
      return {"frequency_hz", "a frequency whose period is in [0.5, 16383] ms"};
    if (!(Scalar(2) * static_cast<Scalar>(pulse_width_us) + static_cast<Scalar>(interphase_us) <
          period_ms() * Scalar(1000)))
      return {"frequency_hz", "a period longer than the pulse (2 x pulse_width_us + interphase_us)"};
    if (!detail::positive_finite(max_charge_per_phase_uC)) return {"max_charge_per_phase_uC", "a finite number > 0"};
    if (!detail::positive_finite(electrode_area_cm2)) return {"electrode_area_cm2", "a finite area > 0"};
    if (!detail::positive_finite(max_rms_current_density_mA_cm2))
      return {"max_rms_current_density_mA_cm2", "a finite number > 0"};
    // The cap against each limit, named by the limit it breaks.
    if (!(charge_uC(current_cap_mA) <= max_charge_per_phase_uC))
      return {"max_charge_per_phase_uC", "a charge >= max_current_mA x pulse_width_us (the cap must not break it)"};
    // I·√(2·PW·f)/A ≤ D, squared (no square root needed).
    const Scalar cap_density = current_cap_mA / electrode_area_cm2;
    if (!(cap_density * cap_density * duty() <= max_rms_current_density_mA_cm2 * max_rms_current_density_mA_cm2))
      return {"max_rms_current_density_mA_cm2",
              "a density >= max_current_mA x sqrt(2 pulse_width_us frequency_hz) / electrode_area_cm2 (the cap must "
              "not break it)"};
    return {};
  }

  // The two controller.safety keys kept here, named as there.
  [[nodiscard]] constexpr ParamError validate_safety() const noexcept {
    if (!(max_current_rate_mA_s > Scalar(0))) return {"max_current_rate_mA_s", "a number > 0 (or unset for no limit)"};
    if (on_stimulator_fault != StimulatorFaultPolicy::motor_takes_over &&
        on_stimulator_fault != StimulatorFaultPolicy::all_off)
      return {"on_stimulator_fault", "motor_takes_over or all_off"};
    return {};
  }

  // The pulse for a (limited) current command.
  [[nodiscard]] constexpr BiphasicPulse<Scalar> pulse(Scalar current_mA) const noexcept {
    return {channel,
            ramp_pulses,
            current_mA,
            static_cast<Scalar>(pulse_width_us),
            static_cast<Scalar>(interphase_us),
            period_ms()};
  }

 private:
  // 2·PW·f: the fraction of the time a current flows.
  [[nodiscard]] constexpr Scalar duty() const noexcept {
    return Scalar(2) * static_cast<Scalar>(pulse_width_us) * Scalar(1e-6) * frequency_hz;
  }
};

// The per-tick stage after SafetySupervisor::limit(): the pulse limits and the
// current slew limit. It only ever lowers the current (and u with it), so it
// cannot undo a cut before it; a stop (0 mA) passes at once.
template <typename Scalar>
class StimulationLimiter {
 public:
  // Precondition: stimulation.validate(cap).ok() and stimulator.validate().ok();
  // limit_mA = stimulation.max_current_mA() (computed once by the caller).
  StimulationLimiter(const StimulationConfig<Scalar>& stimulation, const StimulatorParams<Scalar>& stimulator,
                     Scalar limit_mA, Scalar dt_s) noexcept
      : stimulator_(stimulator), limit_mA_(limit_mA), max_step_mA_(stimulation.max_current_rate_mA_s * dt_s) {}

  struct Output {
    Scalar u_fes;
    Scalar current_mA;
    std::uint32_t status;
  };

  // `applied_u_fes` is the last tick's u (the current the slew limit starts
  // from); `elapsed_ticks` the ticks since it.
  [[nodiscard, gnu::noinline]] Output limit(Scalar u_fes, Scalar current_mA, Scalar applied_u_fes,
                                            std::uint32_t elapsed_ticks) const noexcept {
    Output out{u_fes, current_mA, 0};
    if (out.current_mA > limit_mA_) {
      cut_to(out, limit_mA_);
      out.status |= status::pulse_limited;
    }
    // Rises only: less current is never delayed. From off, the rise starts at
    // the threshold (eq 4 has no current between 0 and I_t).
    if (max_step_mA_ < std::numeric_limits<Scalar>::infinity() && out.current_mA > Scalar(0)) {
      const Scalar from_mA = std::max(stimulator_.current_mA(applied_u_fes), stimulator_.threshold_current_mA);
      const Scalar allowed_mA = from_mA + max_step_mA_ * static_cast<Scalar>(elapsed_ticks);
      if (out.current_mA > allowed_mA) {
        cut_to(out, allowed_mA);
        out.status |= status::current_rate_limited;
      }
    }
    return out;
  }

  [[nodiscard]] Scalar limit_mA() const noexcept { return limit_mA_; }

 private:
  // The current `to_mA` and the u that gives it by eq 4 (0 below the threshold).
  void cut_to(Output& out, Scalar to_mA) const noexcept {
    if (to_mA <= stimulator_.threshold_current_mA) {
      out.u_fes = Scalar(0);
      out.current_mA = Scalar(0);
      return;
    }
    const Scalar span_mA = stimulator_.saturation_current_mA - stimulator_.threshold_current_mA;
    out.u_fes = std::min(out.u_fes, (to_mA - stimulator_.threshold_current_mA) / span_mA);
    out.current_mA = std::min(to_mA, out.current_mA);
  }

  StimulatorParams<Scalar> stimulator_;
  Scalar limit_mA_;
  Scalar max_step_mA_;
};

}  // namespace kneectl
