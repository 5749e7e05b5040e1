// Persistent-dwell-time scheduler (paper eq 12, spec §5) on integer ticks.
// A stage is τ (dwell, FES forced) followed by T (period): during T the motor
// takes over as soon as the fatigue estimate drops below μ_th and keeps the
// knee until the stage ends (the latch). Also the single-actuator baselines
// and a hysteresis threshold rule (no time structure). Real-time safe.
#pragma once

#include <cstdint>

#include "kneectl/parameters.hpp"

namespace kneectl {

// The paper's switch signal δ.
enum class Mode : std::uint8_t {
  motor = 1,
  fes = 2,
};

enum class SchedulerType : std::uint8_t {
  pdt,
  fes_only,    // paper Fig. 7
  robot_only,  // motor all the time
  // The classic switching baseline (Kirsch/Sharma line of work): FES until
  // μ̂ < μ_th, then the motor until μ̂ >= μ_rec, then FES again; no dwell, no
  // stages. Appended so the other values keep their C API codes.
  hysteresis,
  // No loop: the caller's current and torque each tick (open_loop.hpp,
  // HybridController::tick_open_loop; issue 21's identification protocol),
  // bounded by the supervisor; without them, 0 mA and 0 N m. Appended likewise.
  open_loop,
};

template <typename Scalar>
struct SchedulerConfig {
  SchedulerType type = SchedulerType::pdt;
  std::uint64_t dwell_ticks = 1000;   // τ = 10 s at 100 Hz
  std::uint64_t period_ticks = 2000;  // T = 20 s at 100 Hz
  Scalar fatigue_threshold = Scalar(0.95);
  // μ_rec, hysteresis only: the muscle is handed the knee back at or above it.
  Scalar recovery_threshold = Scalar(0.98);

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (period_ticks == 0) return {"period_ticks", "a whole number of ticks > 0"};
    if (dwell_ticks > UINT64_MAX - period_ticks) return {"dwell_ticks", "dwell + period to fit in 64-bit ticks"};
    if (!(detail::finite(fatigue_threshold) && fatigue_threshold >= Scalar(0) && fatigue_threshold <= Scalar(1)))
      return {"fatigue_threshold", "a finite number in [0, 1]"};
    // Equal thresholds would chatter between the actuators every few ticks.
    if (type == SchedulerType::hysteresis &&
        !(detail::finite(recovery_threshold) && recovery_threshold > fatigue_threshold && recovery_threshold <= Scalar(1)))
      return {"recovery_threshold", "a finite number in (fatigue_threshold, 1]"};
    return {};
  }
};

struct SchedulerState {
  bool latched = false;             // pdt: the motor holds to the stage end; hysteresis: the muscle rests
  std::uint64_t latched_stage = 0;  // pdt: the stage the latch belongs to
};

struct ScheduleDecision {
  Mode mode;
  std::uint64_t stage;  // p under pdt, 0 otherwise
};

template <typename Scalar>
class PdtScheduler {
 public:
  constexpr explicit PdtScheduler(const SchedulerConfig<Scalar>& config) noexcept : c_(config) {}

  [[nodiscard]] constexpr const SchedulerConfig<Scalar>& config() const noexcept { return c_; }

  [[nodiscard]] constexpr ScheduleDecision decide(SchedulerState& state, std::uint64_t tick,
                                                  Scalar fatigue_estimate) const noexcept {
    switch (c_.type) {
      case SchedulerType::fes_only:
        return {Mode::fes, 0};
      case SchedulerType::robot_only:
        return {Mode::motor, 0};
      case SchedulerType::hysteresis:
        return decide_hysteresis(state, fatigue_estimate);
      case SchedulerType::open_loop:
        return {Mode::fes, 0};  // no loop runs; HybridController::tick_open_loop reports the mode
      case SchedulerType::pdt:
        break;
    }
    const std::uint64_t stage_ticks = c_.dwell_ticks + c_.period_ticks;
    const std::uint64_t stage = tick / stage_ticks;
    const std::uint64_t in_stage = tick % stage_ticks;
    // The latch belongs to one stage; checking the stage index (not only the
    // dwell) also ends it when the dwell is zero.
    if (in_stage < c_.dwell_ticks || state.latched_stage != stage) state.latched = false;
    if (in_stage < c_.dwell_ticks) return {Mode::fes, stage};
    // A NaN estimate compares false; treat it as fatigued so the motor takes
    // the load rather than stimulating a muscle whose state is unknown.
    if (state.latched || !(fatigue_estimate >= c_.fatigue_threshold)) {
      state.latched = true;
      state.latched_stage = stage;
      return {Mode::motor, stage};
    }
    return {Mode::fes, stage};
  }

  // Ticks from `tick` to the next stage boundary whose dwell forces FES (at
  // most one stage); 0 when no such boundary is known in advance (not pdt,
  // or no dwell). A hand-over can prepare for it (handover.hpp).
  [[nodiscard]] constexpr std::uint64_t ticks_to_forced_fes(std::uint64_t tick) const noexcept {
    if (c_.type != SchedulerType::pdt || c_.dwell_ticks == 0) return 0;
    const std::uint64_t stage_ticks = c_.dwell_ticks + c_.period_ticks;
    return stage_ticks - tick % stage_ticks;
  }

  // Mode before tick 0 (spec §5): robot_only starts on the motor, others on FES.
  [[nodiscard]] constexpr Mode initial_mode() const noexcept {
    return c_.type == SchedulerType::robot_only ? Mode::motor : Mode::fes;
  }

 private:
  [[nodiscard]] constexpr ScheduleDecision decide_hysteresis(SchedulerState& state,
                                                             Scalar fatigue_estimate) const noexcept {
    // NaN compares false both ways: a resting muscle stays resting, a working
    // one is rested, so an unknown state never stimulates.
    if (state.latched) {
      if (fatigue_estimate >= c_.recovery_threshold) state.latched = false;
    } else if (!(fatigue_estimate >= c_.fatigue_threshold)) {
      state.latched = true;
    }
    return {state.latched ? Mode::motor : Mode::fes, 0};
  }

  SchedulerConfig<Scalar> c_;
};

}  // namespace kneectl
