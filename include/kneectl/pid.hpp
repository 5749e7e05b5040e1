// PID with the semantics of spec §4: the error derivative is computed once per
// tick by the caller and shared by both loops, so switching which loop is
// active never produces a derivative kick; the integrator advances only while
// the loop is active. Real-time safe: no heap, no exceptions.
//
// Gains and limits are configuration (PidConfig); the integrator is run state
// (PidState) the caller owns. Anti-windup, derivative filtering and rate
// limits can be added as PidConfig fields with neutral defaults and PidState
// fields, without changing update()'s callers.
#pragma once

#include <algorithm>
#include <limits>

#include "kneectl/parameters.hpp"

namespace kneectl {

template <typename Scalar>
struct PidGains {
  Scalar kp = Scalar(0);  // output per rad of error
  Scalar ki = Scalar(0);  // output per rad·s of integrated error
  Scalar kd = Scalar(0);  // output per rad/s of error rate
};

template <typename Scalar>
struct PidConfig {
  PidGains<Scalar> gains{};
  Scalar output_min = -std::numeric_limits<Scalar>::infinity();
  Scalar output_max = std::numeric_limits<Scalar>::infinity();

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::finite(gains.kp)) return {"kp", "a finite number"};
    if (!detail::finite(gains.ki)) return {"ki", "a finite number"};
    if (!detail::finite(gains.kd)) return {"kd", "a finite number"};
    if (!(output_min <= output_max)) return {"output_min", "output_min <= output_max"};
    return {};
  }
};

template <typename Scalar>
struct PidState {
  Scalar integral_rad_s = Scalar(0);  // ∫ e dt while active
};

// What to do with the incoming loop's integrator at a mode change.
enum class TransferPolicy : unsigned char {
  hold,   // keep it: each loop resumes from where it stopped
  reset,  // start it from zero
};

template <typename Scalar>
struct PidTerms {
  Scalar proportional;
  Scalar integral;
  Scalar derivative;
  Scalar unclamped;
  Scalar output;  // clamped to [output_min, output_max]
};

template <typename Scalar>
class Pid {
 public:
  constexpr explicit Pid(const PidConfig<Scalar>& config) noexcept : c_(config) {}

  [[nodiscard]] constexpr const PidConfig<Scalar>& config() const noexcept { return c_; }

  // One active tick: integrate e over dt, then combine the three terms.
  [[nodiscard]] constexpr PidTerms<Scalar> update(PidState<Scalar>& state, Scalar error_rad,
                                                  Scalar error_rate_rad_s, Scalar dt_s) const noexcept {
    state.integral_rad_s += error_rad * dt_s;
    PidTerms<Scalar> t{};
    t.proportional = c_.gains.kp * error_rad;
    t.integral = c_.gains.ki * state.integral_rad_s;
    t.derivative = c_.gains.kd * error_rate_rad_s;
    t.unclamped = t.proportional + t.integral + t.derivative;
    t.output = std::clamp(t.unclamped, c_.output_min, c_.output_max);
    return t;
  }

  // Called on the incoming loop at a mode change.
  static constexpr void transfer(PidState<Scalar>& state, TransferPolicy policy) noexcept {
    if (policy == TransferPolicy::reset) state.integral_rad_s = Scalar(0);
  }

 private:
  PidConfig<Scalar> c_;
};

}  // namespace kneectl
