// The safety supervisor: the last stage of every tick between the PIDs and the
// Command (docs/safety.md). It checks the measurement before the loops run and
// bounds what they ask for afterwards. Any fault latches: from the tick it is
// found on, the outputs are 0 mA and 0 N·m (or a bounded damping torque, if
// configured) until clear_fault() accepts a valid measurement. The first cause
// is kept. Real-time safe: noexcept, no heap, constant time.
//
// With the default SafetyConfig nothing binds in the paper scenario, and every
// limit is applied with min/max, which return their argument unchanged when it
// is inside, so the paper run keeps its bits.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "kneectl/parameters.hpp"
#include "kneectl/pid.hpp"
#include "kneectl/status.hpp"
#include "kneectl/stimulation.hpp"

namespace kneectl {

// kStimulatorHardLimit_mA, the largest current any configuration may ask
// for, is in parameters.hpp (StimulatorParams checks it too).
// The most missed ticks one tick() catches up in its fatigue model; more is a
// fault anyway (validate() keeps max_missed_ticks at or below it), and this
// bounds the tick's run time.
inline constexpr std::uint32_t kMaxCatchUpTicks = 100;

// Why the outputs are off. Codes are stable: they are the CSV `fault` column
// and the C API's KNEECTL_FAULT_* values (docs/safety.md lists them).
enum class FaultCause : std::uint8_t {
  none = 0,
  emergency_stop = 1,          // the stop input was asserted
  measurement_not_finite = 2,  // θ was NaN or ±inf
  measurement_jump = 3,        // θ moved more than max_step_rad per tick
  sample_repeated = 4,         // the same sample counter for more than max_repeated_samples ticks
  samples_missing = 5,         // the counter skipped more than max_missing_samples samples
  ticks_missed = 6,            // the caller reported more than max_missed_ticks missed ticks
  theta_out_of_range = 7,      // θ beyond [theta_min, theta_max] by more than the margin
  speed_limit = 8,             // |θ̇| from successive samples above max_speed_rad_s
  output_not_finite = 9,       // a PID produced NaN or ±inf
  estimate_not_finite = 10,    // the fatigue model's μ̂ became NaN or ±inf
  // The sample contradicts itself or its source's history: a repeated counter
  // with a changed θ, a counter that vanished after the source had sent one,
  // or more missed ticks reported than the counter advanced.
  sample_inconsistent = 11,
  // A C API call failed (NULL sample, controller not initialised): the
  // command it wrote is the safe state. The C layer latches it; the core never does.
  invalid_call = 12,
  // The stimulator failed under on_stimulator_fault: all_off (stimulation.hpp).
  stimulator = 13,
};

// Plausibility bounds on the safety settings (docs/config.md gives each
// reason). A setting past them validates as "no limit" in all but name, or
// makes a sum such as θ_max + margin overflow; they are refused instead.
inline constexpr double kMaxTorqueCap_Nm = 200.0;           // above any knee exoskeleton motor's peak
inline constexpr double kMaxTorqueRateCap_Nm_s = 100000.0;  // 1,000 N·m per 10 ms tick: beyond that, write .inf (off)
inline constexpr double kThetaLowest_deg = -30.0;           // the knee's hyperextension side, with room
inline constexpr double kThetaHighest_deg = 180.0;          // full flexion of the knee, with room
inline constexpr double kMaxThetaMargin_deg = 30.0;         // a fault margin wider than this is no range check
inline constexpr double kMaxSpeedCap_deg_s = 2000.0;        // above the fastest knee motion (~1,000°/s in kicking)
inline constexpr double kMaxStepCap_deg = 90.0;             // a quarter turn per tick is no motion, only a glitch
inline constexpr std::uint32_t kMaxSampleCountLimit = 100;  // repeated or missing samples tolerated at once

// The largest fault damping b a controller accepts (ControllerConfig::validate()):
// b·dt/J ≤ 2(3 − 2√2) ≈ 0.343. The safe state's damper acts on the speed
// from the last two samples, a tick late: on the inertia alone the speed
// obeys v' = v − (a/2)(v_prev + v) with a = b·dt/J, whose roots are real
// (no overshoot, so no sign flips) for a ≤ 2(3 − 2√2), and which is
// unstable for a ≥ 2 (the ±cap oscillation of issue 20). At 100 Hz with the
// paper's J = 0.769 kg·m² the bound is 26.4 N·m·s/rad. docs/safety.md.
inline constexpr double kMaxFaultDampingPerInertiaRate = 0.34314575050761980;  // 2(3 − 2√2)
// The bound takes the model's J, and a model J above the patient's moves the
// patient's a up by their ratio; so the J it trusts is capped at 2 kg·m²,
// above a heavy adult's shank and foot with an orthosis about the knee
// (about 1.2 kg·m² for a 100 kg adult), which keeps a < 2 for any patient
// J above 0.35 kg·m² however large the model's is.
inline constexpr double kMaxDampingInertia_kgm2 = 2.0;

template <typename Scalar>
struct SafetyConfig {
  Scalar max_current_mA = Scalar(100);  // cap on the stimulation current, ≤ 130 mA
  Scalar max_torque_Nm = Scalar(40);    // cap on |motor torque|
  // Slew limit on the motor torque; +inf = off. Not applied when a fault
  // drops the torque: the safe state comes first.
  Scalar max_torque_rate_Nm_s = std::numeric_limits<Scalar>::infinity();
  // Range of motion (θ, extension positive). At or past a limit a command that
  // drives further out is cut; past it by more than the margin is a fault.
  Scalar theta_min_rad = Scalar(-20) * std::numbers::pi_v<Scalar> / Scalar(180);
  Scalar theta_max_rad = Scalar(90) * std::numbers::pi_v<Scalar> / Scalar(180);  // straight leg
  Scalar theta_margin_rad = Scalar(5) * std::numbers::pi_v<Scalar> / Scalar(180);
  Scalar max_speed_rad_s = Scalar(200) * std::numbers::pi_v<Scalar> / Scalar(180);
  // A change between successive samples larger than this, per elapsed tick,
  // is a sensor fault rather than motion (10°/tick is 1000°/s).
  Scalar max_step_rad = Scalar(10) * std::numbers::pi_v<Scalar> / Scalar(180);
  std::uint32_t max_repeated_samples = 5;  // ticks a sample counter may repeat
  std::uint32_t max_missing_samples = 5;   // samples a counter may skip at once
  std::uint32_t max_missed_ticks = 5;      // ticks the caller may report missed at once
  // Torque −b·θ̇ while faulted, bounded by max_torque_Nm and cut at the range
  // ends like any command; 0 = off (0 N·m). ControllerConfig::validate()
  // bounds b by kMaxFaultDampingPerInertiaRate.
  Scalar fault_damping_Nm_s_rad = Scalar(0);
  // A cap on that damping torque below max_torque_Nm (a safe state that never
  // pushes the limb hard, however fast it moves); 0 = off (max_torque_Nm alone).
  Scalar max_fault_damping_torque_Nm = Scalar(0);
  // Field names as in the C API (kneectl_safety_params).
  [[nodiscard]] constexpr ParamError validate() const noexcept {
    // constexpr: folded at compile time, so no double arithmetic reaches firmware.
    constexpr Scalar lowest_rad = deg(kThetaLowest_deg), highest_rad = deg(kThetaHighest_deg);
    constexpr Scalar margin_cap_rad = deg(kMaxThetaMargin_deg), speed_cap_rad_s = deg(kMaxSpeedCap_deg_s);
    constexpr Scalar step_cap_rad = deg(kMaxStepCap_deg);
    if (!(detail::positive_finite(max_current_mA) && max_current_mA <= Scalar(kStimulatorHardLimit_mA)))
      return {"max_current_mA", "a number in (0, 130] mA"};
    if (!(detail::positive_finite(max_torque_Nm) && max_torque_Nm <= Scalar(kMaxTorqueCap_Nm)))
      return {"max_torque_Nm", "a number in (0, 200] N·m"};
    if (!(max_torque_rate_Nm_s > Scalar(0) && (max_torque_rate_Nm_s <= Scalar(kMaxTorqueRateCap_Nm_s) ||
                                               max_torque_rate_Nm_s == std::numeric_limits<Scalar>::infinity())))
      return {"max_torque_rate_Nm_s", "a number in (0, 100000] N·m/s (or unset for no limit)"};
    if (!(detail::finite(theta_min_rad) && theta_min_rad >= lowest_rad))
      return {"theta_min_rad", "an angle in [-30, 180] deg"};
    if (!(detail::finite(theta_max_rad) && theta_max_rad > theta_min_rad && theta_max_rad <= highest_rad))
      return {"theta_max_rad", "an angle > theta_min, in [-30, 180] deg"};
    if (!(detail::finite(theta_margin_rad) && theta_margin_rad >= Scalar(0) &&
          theta_margin_rad <= margin_cap_rad))
      return {"theta_margin_rad", "an angle in [0, 30] deg"};
    if (!(detail::positive_finite(max_speed_rad_s) && max_speed_rad_s <= speed_cap_rad_s))
      return {"max_speed_rad_s", "a speed in (0, 2000] deg/s"};
    if (!(detail::positive_finite(max_step_rad) && max_step_rad <= step_cap_rad))
      return {"max_step_rad", "an angle in (0, 90] deg"};
    if (max_repeated_samples > kMaxSampleCountLimit) return {"max_repeated_samples", "an integer in [0, 100]"};
    if (max_missing_samples > kMaxSampleCountLimit) return {"max_missing_samples", "an integer in [0, 100]"};
    if (max_missed_ticks > kMaxCatchUpTicks) return {"max_missed_ticks", "an integer in [0, 100]"};
    if (!(detail::finite(fault_damping_Nm_s_rad) && fault_damping_Nm_s_rad >= Scalar(0)))
      return {"fault_damping_Nm_s_rad", "a finite number >= 0"};
    if (!(max_fault_damping_torque_Nm >= Scalar(0) && max_fault_damping_torque_Nm <= Scalar(kMaxTorqueCap_Nm)))
      return {"max_fault_damping_torque_Nm", "a number in [0, 200] N·m (0: max_torque_Nm alone)"};
    return {};
  }

 private:
  static constexpr Scalar deg(double degrees) noexcept {
    return static_cast<Scalar>(degrees * std::numbers::pi / 180.0);
  }
};

// One tick's input from the sensor side.
template <typename Scalar>
struct SensorSample {
  Scalar theta_rad = Scalar(0);
  // The sensor's sample counter (wraps modulo 2^32); checked only when
  // has_sequence is set. A counter that repeats means the sample is old.
  std::uint32_t sequence = 0;
  bool has_sequence = false;
  // Ticks the caller could not run since the previous tick() (overruns);
  // time, integrators and the fatigue model advance over them.
  std::uint32_t missed_ticks = 0;
  bool emergency_stop = false;  // level of the stop input; asserted = fault
};

// Run state; part of ControllerState.
template <typename Scalar>
struct SafetyState {
  FaultCause fault = FaultCause::none;  // the first cause, latched
  // The stimulator's fault, latched apart from `fault` (with motor_takes_over
  // the motor keeps driving); kept over clear(), cleared by
  // HybridController::clear_stimulator_fault() or a reset. In the padding
  // before fault_tick, so the run state does not grow.
  StimulatorFault stimulator_fault = StimulatorFault::none;
  bool takeover_started = false;  // the motor loop has been started from the estimated FES torque
  std::uint64_t fault_tick = 0;         // tick the fault latched on
  bool have_sample = false;             // a new, valid sample has been seen since start or clear
  Scalar last_theta_rad = Scalar(0);    // the last new sample
  std::uint32_t last_sequence = 0;
  bool sequence_known = false;           // last_sequence came from a sample that had one
  bool counter_expected = false;         // a counted source was cleared with a bare sample: the next one needs a counter
  std::uint32_t ticks_since_sample = 0;  // ticks since the last new sample
  std::uint32_t repeated = 0;            // consecutive ticks with a repeated counter
  Scalar speed_rad_s = Scalar(0);        // from the last two new samples; 0 when unknown
  bool speed_known = false;
  Scalar applied_torque_Nm = Scalar(0);  // last torque sent (for the slew limit)

  [[nodiscard]] constexpr bool faulted() const noexcept { return fault != FaultCause::none; }
};

// What limit() sends to the actuators.
template <typename Scalar>
struct SafeOutput {
  Scalar motor_torque_Nm;
  Scalar u_fes;
  Scalar current_mA;
  std::uint32_t status;
};

template <typename Scalar>
class SafetySupervisor {
 public:
  // Precondition: config.validate().ok() and stimulator.validate().ok().
  constexpr SafetySupervisor(const SafetyConfig<Scalar>& config, const StimulatorParams<Scalar>& stimulator,
                             Scalar dt_s) noexcept
      : c_(config), stimulator_(stimulator), dt_s_(dt_s), max_u_(std::max(Scalar(0), max_u_for(config, stimulator))) {}

  [[nodiscard]] constexpr const SafetyConfig<Scalar>& config() const noexcept { return c_; }

  // Step 1 of a tick: checks the sample and latches the first fault found.
  // Returns the status bits it sets (sample_repeated, ticks_missed,
  // measurement_not_finite is left to the controller).
  std::uint32_t check_sample(SafetyState<Scalar>& s, const SensorSample<Scalar>& sample,
                             std::uint64_t tick) const noexcept {
    std::uint32_t bits = 0;
    if (sample.missed_ticks > 0) bits |= status::ticks_missed;
    const std::uint32_t elapsed = elapsed_ticks(sample);
    s.ticks_since_sample = saturating_add(s.ticks_since_sample, elapsed);

    if (sample.emergency_stop) latch(s, FaultCause::emergency_stop, tick);
    if (sample.missed_ticks > c_.max_missed_ticks) latch(s, FaultCause::ticks_missed, tick);
    if (!std::isfinite(sample.theta_rad)) {
      latch(s, FaultCause::measurement_not_finite, tick);
      s.speed_known = false;
      return bits;
    }

    // Freshness: a counter that did not move is the old sample again.
    bool fresh = true;
    // A sample that fails a check this tick, whether or not a fault was
    // latched before, gives no speed the safe state's damper may act on.
    bool suspect = sample.missed_ticks > 0;  // the last torque was held m + 1 periods: no damping on it
    // A source that has sent counters keeps sending them: a sample without
    // one could be anything, so the counter checks cannot be dodged by
    // toggling has_sequence.
    if ((s.sequence_known || s.counter_expected) && !sample.has_sequence) {
      latch(s, FaultCause::sample_inconsistent, tick);
      suspect = true;
    }
    if (sample.has_sequence && s.sequence_known) {
      const std::uint32_t advance = sample.sequence - s.last_sequence;  // modulo 2^32
      if (advance == 0) {
        fresh = false;
        bits |= status::sample_repeated;
        // The same counter is the same sample: a sensor that re-sends its
        // last sample re-sends its value. A changed θ under an old counter is
        // a glitch the jump and speed checks would not see (they look at
        // fresh samples only), so it is a fault itself.
        if (sample.theta_rad != s.last_theta_rad) latch(s, FaultCause::sample_inconsistent, tick);
        if (++s.repeated > c_.max_repeated_samples) latch(s, FaultCause::sample_repeated, tick);
      } else if (advance > s.ticks_since_sample && advance - s.ticks_since_sample > c_.max_missing_samples) {
        // Skipped samples: more counts than periods since the last fresh
        // sample (honest missed ticks and repeats are periods too).
        latch(s, FaultCause::samples_missing, tick);
        suspect = true;
      }
      // m missed ticks are m + 1 periods, over which a sensor sampling once a
      // period advanced its counter m + 1 times. A smaller advance means the
      // claim is false, and believing it would widen the jump and speed
      // checks m + 1 times (issue 20: 1,146°/s unflagged).
      if (sample.missed_ticks > 0 && advance < elapsed) {
        latch(s, FaultCause::sample_inconsistent, tick);
        suspect = true;
      }
    }
    // A speed is believed only while samples keep coming (fault damping uses it).
    if (!fresh) s.speed_known = false;
    if (fresh) {
      s.repeated = 0;
      if (s.have_sample) {
        const Scalar elapsed_s = static_cast<Scalar>(s.ticks_since_sample) * dt_s_;
        const Scalar step_rad = sample.theta_rad - s.last_theta_rad;
        s.speed_rad_s = step_rad / elapsed_s;
        // Without a counter nothing confirms missed ticks, so the checks
        // judge the step as if one period passed (fail-safe: an honest
        // overrun on a bare sample may trip them; a false claim cannot
        // widen them).
        const std::uint32_t judged_ticks = sample.has_sequence ? s.ticks_since_sample : 1u;
        const Scalar judged_speed_rad_s = step_rad / (static_cast<Scalar>(judged_ticks) * dt_s_);
        if (std::abs(step_rad) > c_.max_step_rad * static_cast<Scalar>(judged_ticks)) {
          latch(s, FaultCause::measurement_jump, tick);
          suspect = true;
        } else if (std::abs(judged_speed_rad_s) > c_.max_speed_rad_s) {
          // Real motion or a glitch: either way no speed to damp against
          // (a sensor alternating under max_step would make the damper flip).
          latch(s, FaultCause::speed_limit, tick);
          suspect = true;
        }
        s.speed_known = !suspect;
      }
      s.have_sample = true;
      s.last_theta_rad = sample.theta_rad;
      s.last_sequence = sample.sequence;
      s.sequence_known = s.sequence_known || sample.has_sequence;
      if (sample.has_sequence) s.counter_expected = false;  // sequence_known carries it from here
      s.ticks_since_sample = 0;
    }
    if (suspect) s.speed_known = false;

    if (sample.theta_rad < c_.theta_min_rad - c_.theta_margin_rad ||
        sample.theta_rad > c_.theta_max_rad + c_.theta_margin_rad)
      latch(s, FaultCause::theta_out_of_range, tick);
    return bits;
  }

  // Step 2: bounds what the active loop asks for. `theta_rad` is this tick's
  // (finite) measurement; call only while not faulted.
  SafeOutput<Scalar> limit(SafetyState<Scalar>& s, Scalar motor_torque_Nm, Scalar u_fes, Scalar theta_rad,
                           std::uint32_t elapsed_ticks, std::uint64_t tick) const noexcept {
    if (!std::isfinite(motor_torque_Nm) || !std::isfinite(u_fes)) {
      latch(s, FaultCause::output_not_finite, tick);
      return safe_output(s);
    }
    std::uint32_t bits = 0;
    // Order matters: the slew limit first, then the cap, then the range cut,
    // so that nothing after the range cut can push outward again. The range
    // cut and the safe state may step the torque toward 0 faster than the
    // slew limit: stopping the push comes first.
    if (slew_limited()) {
      const PidOutputLimits<Scalar> w = slew_window(s, elapsed_ticks);
      if (motor_torque_Nm < w.min || motor_torque_Nm > w.max) {
        motor_torque_Nm = std::clamp(motor_torque_Nm, w.min, w.max);
        bits |= status::torque_rate_limited;
      }
    }
    if (std::abs(motor_torque_Nm) > c_.max_torque_Nm) {
      motor_torque_Nm = std::clamp(motor_torque_Nm, -c_.max_torque_Nm, c_.max_torque_Nm);
      bits |= status::torque_limited;
    }
    // Soft range: at or past a limit, nothing may push further out. FES and a
    // positive torque extend the knee (θ grows).
    if (theta_rad >= c_.theta_max_rad && (motor_torque_Nm > Scalar(0) || u_fes > Scalar(0))) {
      motor_torque_Nm = std::min(motor_torque_Nm, Scalar(0));
      u_fes = Scalar(0);
      bits |= status::range_limited;
    } else if (theta_rad <= c_.theta_min_rad && motor_torque_Nm < Scalar(0)) {
      motor_torque_Nm = Scalar(0);
      bits |= status::range_limited;
    }
    if (u_fes > max_u_) {
      u_fes = max_u_;
      bits |= status::current_limited;
    }
    // Eq 4 of the capped u can round one ulp above the cap; the cap wins.
    Scalar current_mA = stimulator_.current_mA(u_fes);
    if (current_mA > c_.max_current_mA) {
      current_mA = c_.max_current_mA;
      bits |= status::current_limited;
    }
    s.applied_torque_Nm = motor_torque_Nm;
    return {motor_torque_Nm, u_fes, current_mA, bits};
  }

  // Step 3: the fatigue model must stay finite, or the scheduler and the
  // restart after a clear would act on nothing.
  void check_estimate(SafetyState<Scalar>& s, Scalar fatigue_estimate, std::uint64_t tick) const noexcept {
    if (!std::isfinite(fatigue_estimate)) latch(s, FaultCause::estimate_not_finite, tick);
  }

  // The window limit() will allow this tick, for the PIDs' anti-windup:
  // the torque cap within the slew window, and u up to the current cap.
  [[nodiscard]] PidOutputLimits<Scalar> torque_window(const SafetyState<Scalar>& s,
                                                      std::uint32_t elapsed_ticks) const noexcept {
    PidOutputLimits<Scalar> w{-c_.max_torque_Nm, c_.max_torque_Nm};
    if (slew_limited()) {
      const PidOutputLimits<Scalar> slew = slew_window(s, elapsed_ticks);
      w.min = std::max(w.min, slew.min);
      w.max = std::min(w.max, slew.max);
    }
    return w;
  }
  [[nodiscard]] PidOutputLimits<Scalar> stimulation_window() const noexcept {
    return {Scalar(0), std::min(Scalar(1), max_u_)};
  }

  // The outputs while faulted: no stimulation; no torque, or damping against
  // the last known speed when configured and the sensor is still believed.
  // The damping torque is a command like any other: capped, and cut at the
  // range ends where it would push further out (θ from the last fresh
  // sample, which the trusted speed came with).
  SafeOutput<Scalar> safe_output(SafetyState<Scalar>& s) const noexcept {
    Scalar torque_Nm = Scalar(0);
    std::uint32_t bits = status::fault;
    if (c_.fault_damping_Nm_s_rad > Scalar(0) && s.speed_known && damping_trusted(s.fault)) {
      const Scalar wanted_Nm = -c_.fault_damping_Nm_s_rad * s.speed_rad_s;
      const Scalar cap_Nm = c_.max_fault_damping_torque_Nm > Scalar(0)
                                ? std::min(c_.max_fault_damping_torque_Nm, c_.max_torque_Nm)
                                : c_.max_torque_Nm;
      torque_Nm = std::clamp(wanted_Nm, -cap_Nm, cap_Nm);
      if (torque_Nm != wanted_Nm) bits |= status::torque_limited;
      if ((s.last_theta_rad >= c_.theta_max_rad && torque_Nm > Scalar(0)) ||
          (s.last_theta_rad <= c_.theta_min_rad && torque_Nm < Scalar(0))) {
        torque_Nm = Scalar(0);
        bits |= status::range_limited;
      }
      if (!std::isfinite(torque_Nm)) torque_Nm = Scalar(0);
    }
    s.applied_torque_Nm = torque_Nm;
    return {torque_Nm, Scalar(0), Scalar(0), bits};
  }

  // Leaves the fault state when `sample` is valid: finite, inside the range
  // plus margin, stop released. Returns none on success, else what blocks.
  // The history restarts at this sample, so the next tick cannot trip on it.
  FaultCause clear(SafetyState<Scalar>& s, const SensorSample<Scalar>& sample) const noexcept {
    if (sample.emergency_stop) return FaultCause::emergency_stop;
    if (!std::isfinite(sample.theta_rad)) return FaultCause::measurement_not_finite;
    if (sample.theta_rad < c_.theta_min_rad - c_.theta_margin_rad ||
        sample.theta_rad > c_.theta_max_rad + c_.theta_margin_rad)
      return FaultCause::theta_out_of_range;
    const Scalar applied_torque_Nm = s.applied_torque_Nm;
    const bool counted_source = s.sequence_known || s.counter_expected;
    s = SafetyState<Scalar>{};
    s.applied_torque_Nm = applied_torque_Nm;  // the slew limit continues from what is applied
    s.have_sample = true;
    s.last_theta_rad = sample.theta_rad;
    s.last_sequence = sample.sequence;
    s.sequence_known = sample.has_sequence;
    // A bare clear of a counted source: the next counter starts a new
    // baseline, but a bare sample is still a fault (the clear is no way to
    // turn the counter checks off).
    s.counter_expected = counted_source && !sample.has_sequence;
    return FaultCause::none;
  }

  // Latches `cause` unless a fault is already latched (the first cause wins).
  static constexpr void latch(SafetyState<Scalar>& s, FaultCause cause, std::uint64_t tick) noexcept {
    if (s.faulted()) return;
    s.fault = cause;
    s.fault_tick = tick;
  }

  [[nodiscard]] static constexpr std::uint32_t elapsed_ticks(const SensorSample<Scalar>& sample) noexcept {
    return saturating_add(sample.missed_ticks, 1u);
  }

 private:
  [[nodiscard]] constexpr bool slew_limited() const noexcept {
    return c_.max_torque_rate_Nm_s < std::numeric_limits<Scalar>::infinity();
  }
  // The torques the slew limit allows after `elapsed_ticks`, around the last applied one.
  [[nodiscard]] constexpr PidOutputLimits<Scalar> slew_window(const SafetyState<Scalar>& s,
                                                              std::uint32_t elapsed_ticks) const noexcept {
    const Scalar max_step_Nm = c_.max_torque_rate_Nm_s * dt_s_ * static_cast<Scalar>(elapsed_ticks);
    return {s.applied_torque_Nm - max_step_Nm, s.applied_torque_Nm + max_step_Nm};
  }

  // The u at which eq 4 reaches the current cap (above 1 when it cannot).
  static constexpr Scalar max_u_for(const SafetyConfig<Scalar>& c, const StimulatorParams<Scalar>& st) noexcept {
    return (c.max_current_mA - st.threshold_current_mA) / (st.saturation_current_mA - st.threshold_current_mA);
  }

  // Damping needs a believable speed: not after a sensor fault.
  static constexpr bool damping_trusted(FaultCause cause) noexcept {
    switch (cause) {
      case FaultCause::measurement_not_finite:
      case FaultCause::measurement_jump:
      case FaultCause::sample_repeated:
      case FaultCause::samples_missing:
      case FaultCause::sample_inconsistent:
        return false;
      default:
        return true;
    }
  }

  static constexpr std::uint32_t saturating_add(std::uint32_t a, std::uint32_t b) noexcept {
    return a > UINT32_MAX - b ? UINT32_MAX : a + b;
  }

  SafetyConfig<Scalar> c_;
  StimulatorParams<Scalar> stimulator_;
  Scalar dt_s_;
  Scalar max_u_;
};

}  // namespace kneectl
