// PID with the semantics of spec §4: the error derivative is computed once per
// tick by the caller and shared by both loops, so switching which loop is
// active never produces a derivative kick; the integrator advances only while
// the loop is active. Real-time safe: no heap, no exceptions, no clocks.
//
// Gains, limits and options are configuration (PidConfig); the integrator and
// the derivative filter are run state (PidState) the caller owns. Every option
// (anti-windup, integral clamp, derivative filter, derivative on measurement)
// is off by default, and with all of them off update() computes exactly what
// it computed before they existed, bit for bit. docs/pid.md has the equations,
// units and discretisation, and a comparison with other PIDs.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "kneectl/parameters.hpp"

namespace kneectl {

namespace detail {
// √x for finite x > 0 (others returned as they are) without libm: newlib's sqrtf sets errno, which links its
// 1 KiB reentrancy struct into the firmware image. x is scaled by powers of 4
// into [1, 4) (exact), then 6 Newton steps from 1.5 (relative error 0.5 →
// 0.08 → 3e-3 → 5e-6 → 1e-11 → 1e-22): within an ulp or two of std::sqrt.
// Configuration-time only (Pid's constructor).
template <typename Scalar>
[[nodiscard]] constexpr Scalar sqrt_positive(Scalar x) noexcept {
  if (!(x > Scalar(0) && x <= std::numeric_limits<Scalar>::max())) return x;  // 0, inf, NaN: as is, and no endless loop
  Scalar scale = Scalar(1);
  while (x >= Scalar(4)) {
    x /= Scalar(4);
    scale *= Scalar(2);
  }
  while (x < Scalar(1)) {
    x *= Scalar(4);
    scale /= Scalar(2);
  }
  Scalar y = Scalar(1.5);
  for (int i = 0; i < 6; ++i) y = Scalar(0.5) * (y + x / y);
  return y * scale;
}
}  // namespace detail

template <typename Scalar>
struct PidGains {
  Scalar kp = Scalar(0);  // output per rad of error
  Scalar ki = Scalar(0);  // output per rad·s of integrated error
  Scalar kd = Scalar(0);  // output per rad/s of error rate
};

// How the integrator is kept from winding up while the output is limited.
enum class AntiWindup : std::uint8_t {
  none,                     // integrate e every active tick (spec §4, the paper)
  conditional_integration,  // skip the tick's increment if it would push a limited output further out
  back_calculation,         // feed (u_sat − u_unsat) back into the integrator with time constant T_t
};

// What the D term differentiates.
enum class DerivativeOn : std::uint8_t {
  error,        // de/dt (spec §4, the paper)
  measurement,  // −dθ/dt: no kick from the reference's own motion
};

// Output units ("out") are N·m for the motor loop and the unitless
// stimulation level u for the FES loop. Every option defaults to "off".
template <typename Scalar>
struct PidConfig {
  PidGains<Scalar> gains{};
  Scalar output_min = -std::numeric_limits<Scalar>::infinity();  // out
  Scalar output_max = std::numeric_limits<Scalar>::infinity();   // out
  AntiWindup anti_windup = AntiWindup::none;
  DerivativeOn derivative_on = DerivativeOn::error;
  // back_calculation's T_t; 0 picks √(kd/ki), else kp/ki, else one tick (Pid resolves it).
  Scalar tracking_time_constant_s = Scalar(0);
  // Limits on the integral term ki·∫e dt (out), applied to the state; ±inf = none.
  Scalar integral_min = -std::numeric_limits<Scalar>::infinity();
  Scalar integral_max = std::numeric_limits<Scalar>::infinity();
  // First-order low-pass on the D term's rate (backward Euler); 0 = off.
  Scalar derivative_filter_tau_s = Scalar(0);

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::finite(gains.kp)) return {"kp", "a finite number"};
    if (!detail::finite(gains.ki)) return {"ki", "a finite number"};
    if (!detail::finite(gains.kd)) return {"kd", "a finite number"};
    // The limits must hold 0 ("nothing"), or the loop pushes even at zero
    // error (issue 20: FES output_min 0.9 stimulated at 55.8 mA with the knee
    // 20° above target), and must leave the loop some room.
    // Each limit named when it is the culprit: a NaN or negative output_max
    // is output_max's error, an empty window ([0, 0]) output_min's.
    if (!(output_min <= Scalar(0))) return {"output_min", "output_min <= 0 and < output_max"};
    if (!(output_max >= Scalar(0))) return {"output_max", "output_max >= 0 and > output_min"};
    if (!(output_min < output_max)) return {"output_min", "output_min <= 0 and < output_max"};
    if (anti_windup != AntiWindup::none && anti_windup != AntiWindup::conditional_integration &&
        anti_windup != AntiWindup::back_calculation)
      return {"anti_windup", "none, conditional_integration or back_calculation"};
    if (derivative_on != DerivativeOn::error && derivative_on != DerivativeOn::measurement)
      return {"derivative_on", "error or measurement"};
    if (!(detail::finite(tracking_time_constant_s) && tracking_time_constant_s >= Scalar(0)))
      return {"tracking_time_constant_s", "a finite number >= 0 (0: the default rule)"};
    // The reset integral (0) must lie inside the clamp, so reset and start-up do not jump.
    if (!(integral_min <= Scalar(0))) return {"integral_min", "a number <= 0 and <= integral_max (-.inf: none)"};
    if (!(integral_max >= Scalar(0))) return {"integral_max", "a number >= 0 and >= integral_min (.inf: none)"};
    if (!(detail::finite(derivative_filter_tau_s) && derivative_filter_tau_s >= Scalar(0)))
      return {"derivative_filter_tau_s", "a finite number >= 0 (0: no filter)"};
    return {};
  }
};

template <typename Scalar>
struct PidState {
  Scalar integral_rad_s = Scalar(0);  // ∫ e dt while active
  Scalar rate_rad_s = Scalar(0);      // the D term's rate: selected and filtered, updated every tick
};

// What to do with the incoming loop's integrator at a mode change.
enum class TransferPolicy : unsigned char {
  hold,   // keep it: each loop resumes from where it stopped
  reset,  // start it from zero
};

// An output window imposed downstream of the PID for this tick (a safety
// supervisor's torque or current cap, or a rate limit's window around the last
// applied output), in output units. update() intersects it with the
// configured output limits, so the clamp and the anti-windup see what will
// actually be applied. A NaN bound is no bound. Precondition: min <= max.
template <typename Scalar>
struct PidOutputLimits {
  Scalar min = -std::numeric_limits<Scalar>::infinity();
  Scalar max = std::numeric_limits<Scalar>::infinity();
};

template <typename Scalar>
struct PidTerms {
  Scalar proportional;
  Scalar integral;
  Scalar derivative;
  Scalar unclamped;
  Scalar output;  // clamped to the output limits (config ∩ applied)
};

template <typename Scalar>
class Pid {
 public:
  // Resolves tracking_time_constant_s = 0 to the default rule once, here, as
  // control_toolbox does: config() then holds the value in use (0 only when
  // no gain-based rule applies, which means one tick).
  constexpr explicit Pid(const PidConfig<Scalar>& config) noexcept : c_(config) {
    if (!(c_.tracking_time_constant_s > Scalar(0))) c_.tracking_time_constant_s = default_tracking_time_constant_s(c_.gains);
  }

  // √(kd/ki) if kd, ki > 0 (s, since kd/ki is in s²), else kp/ki if kp, ki > 0, else 0.
  [[nodiscard]] static constexpr Scalar default_tracking_time_constant_s(const PidGains<Scalar>& g) noexcept {
    if (g.ki > Scalar(0) && g.kd > Scalar(0)) return detail::sqrt_positive(g.kd / g.ki);
    if (g.ki > Scalar(0) && g.kp > Scalar(0)) return g.kp / g.ki;
    return Scalar(0);
  }

  [[nodiscard]] constexpr const PidConfig<Scalar>& config() const noexcept { return c_; }

  // Once per tick for both loops, active or not (this is what keeps a filtered
  // derivative from kicking at a switch): selects de/dt or −dθ/dt, filters it,
  // stores it in state.rate_rad_s and returns it for update(). The two raw rates
  // are the shared per-tick differences. With the defaults it returns
  // error_rate_rad_s unchanged.
  [[nodiscard]] constexpr Scalar derivative_rate(PidState<Scalar>& state, Scalar error_rate_rad_s,
                                                 Scalar measurement_rate_rad_s, Scalar dt_s) const noexcept {
    const Scalar raw = c_.derivative_on == DerivativeOn::measurement ? -measurement_rate_rad_s : error_rate_rad_s;
    if (c_.derivative_filter_tau_s > Scalar(0)) {
      // Backward Euler of τ ẏ + y = x: y_k = y_{k−1} + dt/(τ + dt) · (x_k − y_{k−1}).
      state.rate_rad_s += dt_s / (c_.derivative_filter_tau_s + dt_s) * (raw - state.rate_rad_s);
      if (!std::isfinite(state.rate_rad_s)) state.rate_rad_s = std::isfinite(raw) ? raw : Scalar(0);
    } else {
      state.rate_rad_s = raw;
    }
    return state.rate_rad_s;
  }

  // One active tick: integrate e over dt, then combine the three terms, the
  // output clamped to [output_min, output_max].
  [[nodiscard]] constexpr PidTerms<Scalar> update(PidState<Scalar>& state, Scalar error_rad,
                                                  Scalar error_rate_rad_s, Scalar dt_s) const noexcept {
    return step(state, error_rad, error_rate_rad_s, dt_s, c_.output_min, c_.output_max);
  }

  // The same, with the output also limited to `applied` (see PidOutputLimits).
  [[nodiscard]] constexpr PidTerms<Scalar> update(PidState<Scalar>& state, Scalar error_rad, Scalar error_rate_rad_s,
                                                  Scalar dt_s, const PidOutputLimits<Scalar>& applied) const noexcept {
    const Scalar lo = applied.min > c_.output_min ? applied.min : c_.output_min;
    const Scalar hi = applied.max < c_.output_max ? applied.max : c_.output_max;
    return step(state, error_rad, error_rate_rad_s, dt_s, lo, hi);
  }

  // Bumpless (re-)start: sets the integrator so that an update(state, error,
  // error_rate, dt) called next returns target_output, clamped first to the
  // output limits and then by the integral clamp. For a fault clear or a
  // hand-over, between transfer() and update() of the same tick. With ki = 0
  // the integrator is zeroed (it cannot move the output); a non-finite
  // argument leaves the state untouched.
  constexpr void initialise_output(PidState<Scalar>& state, Scalar target_output, Scalar error_rad,
                                   Scalar error_rate_rad_s, Scalar dt_s) const noexcept {
    if (!(std::isfinite(target_output) && std::isfinite(error_rad) && std::isfinite(error_rate_rad_s) &&
          std::isfinite(dt_s)))
      return;
    if (c_.gains.ki == Scalar(0)) {
      state.integral_rad_s = Scalar(0);
      return;
    }
    const Scalar target = clamp(target_output, c_.output_min, c_.output_max);
    const Scalar needed_term = target - c_.gains.kp * error_rad - c_.gains.kd * error_rate_rad_s;
    const Scalar integral = clamp(needed_term, c_.integral_min, c_.integral_max) / c_.gains.ki - error_rad * dt_s;
    if (std::isfinite(integral)) state.integral_rad_s = integral;
  }

  // The back-calculation time constant in use at this dt: the configured one
  // (or the default rule), never less than one tick, so the discrete tracking
  // loop (a factor 1 − dt/T_t per tick) cannot overshoot.
  [[nodiscard]] constexpr Scalar tracking_time_constant_s(Scalar dt_s) const noexcept {
    return c_.tracking_time_constant_s > dt_s ? c_.tracking_time_constant_s : dt_s;
  }

  // Called on the incoming loop at a mode change. The derivative filter is
  // not touched: it has been running all along.
  static constexpr void transfer(PidState<Scalar>& state, TransferPolicy policy) noexcept {
    if (policy == TransferPolicy::reset) state.integral_rad_s = Scalar(0);
  }

 private:
  // std::clamp's result for lo <= hi (NaN v stays NaN), and defined (hi) when
  // a caller's window is inverted.
  static constexpr Scalar clamp(Scalar v, Scalar lo, Scalar hi) noexcept {
    const Scalar above_lo = v < lo ? lo : v;
    return hi < above_lo ? hi : above_lo;
  }

  // The integral clamp on ki·I and the finite guard: a non-finite candidate is
  // rejected and the last finite value kept (0 if there is none).
  constexpr Scalar limit_integral(Scalar candidate, Scalar previous) const noexcept {
    const Scalar ki = c_.gains.ki;
    if (ki != Scalar(0)) {
      const Scalar term = ki * candidate;
      if (term > c_.integral_max) candidate = c_.integral_max / ki;
      if (term < c_.integral_min) candidate = c_.integral_min / ki;
    }
    if (std::isfinite(candidate)) return candidate;
    return std::isfinite(previous) ? previous : Scalar(0);
  }

  // Not inlined: both loops call it, and two inlined copies cost firmware flash.
  [[gnu::noinline]] constexpr PidTerms<Scalar> step(PidState<Scalar>& state, Scalar error_rad, Scalar error_rate_rad_s, Scalar dt_s,
                                  Scalar lo, Scalar hi) const noexcept {
    const PidGains<Scalar>& g = c_.gains;
    const Scalar previous = state.integral_rad_s;
    PidTerms<Scalar> t{};
    t.proportional = g.kp * error_rad;
    t.derivative = g.kd * error_rate_rad_s;

    Scalar integral = limit_integral(previous + error_rad * dt_s, previous);
    if (c_.anti_windup == AntiWindup::conditional_integration) {
      // When, with this tick's increment, the output would be beyond a limit
      // and the increment pushes further that way, take only the part of it
      // that brings the output to the limit (none if the output is there
      // already): the output reaches its limit exactly instead of stopping
      // short of it (docs/pid.md). push ≠ 0 implies ki ≠ 0.
      const Scalar push = g.ki * error_rad;
      const Scalar with_increment = t.proportional + g.ki * integral + t.derivative;
      const Scalar without_increment = t.proportional + g.ki * previous + t.derivative;
      const bool over_hi = with_increment > hi && push > Scalar(0);
      const bool under_lo = with_increment < lo && push < Scalar(0);
      if (over_hi || under_lo) {
        const Scalar limit = over_hi ? hi : lo;
        const bool at_limit = over_hi ? without_increment >= hi : without_increment <= lo;
        integral = at_limit ? previous : (limit - t.proportional - t.derivative) / g.ki;
        integral = limit_integral(integral, previous);
      }
    }

    t.integral = g.ki * integral;
    t.unclamped = t.proportional + t.integral + t.derivative;
    t.output = clamp(t.unclamped, lo, hi);

    if (c_.anti_windup == AntiWindup::back_calculation && g.ki != Scalar(0) && t.output != t.unclamped) {
      // d(ki·I)/dt = ki·e + (u_sat − u_unsat)/T_t, with I in rad·s:
      // dI/dt = e + (u_sat − u_unsat)/(ki·T_t). Forward Euler on the tracking
      // term, so it acts from the next tick (this tick's output is u_sat).
      const Scalar tracking = (t.output - t.unclamped) * dt_s / (g.ki * tracking_time_constant_s(dt_s));
      integral = limit_integral(integral + tracking, integral);
    }
    state.integral_rad_s = integral;
    return t;
  }

  PidConfig<Scalar> c_;
};

}  // namespace kneectl
