// HybridController: the firmware entry point. One tick() per 10 ms control
// period takes the measured knee angle and returns the motor torque and the
// stimulation command (spec §4), both passed through the safety supervisor
// (safety_supervisor.hpp, docs/safety.md). Everything that can fail is checked by
// ControllerConfig::validate() before construction; tick() is noexcept, does
// not allocate, reads no clock and does no I/O.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "kneectl/fatigue_source.hpp"
#include "kneectl/handover.hpp"
#include "kneectl/open_loop.hpp"
#include "kneectl/parameters.hpp"
#include "kneectl/pdt_scheduler.hpp"
#include "kneectl/pid.hpp"
#include "kneectl/reference.hpp"
#include "kneectl/safety_supervisor.hpp"

namespace kneectl {

// Bounds that keep one tick's work finite and its arithmetic in range.
inline constexpr double kMaxRate_hz = 10000.0;
// Below 20 Hz one tick of stimulation carries the knee far past the range
// before the next check (issue 20: 38 mA for 1 s took it from 4° to 98.8°);
// 20 Hz is 50 ms, the order of the muscle's activation time constant.
inline constexpr double kMinRate_hz = 20.0;
inline constexpr std::uint32_t kMaxObserverSubsteps = 1'000'000;

template <typename Scalar>
struct ControllerConfig {
  Scalar rate_hz = Scalar(100);
  ReferenceConfig<Scalar> reference{};
  PidConfig<Scalar> motor_pid{{Scalar(231.17), Scalar(454.32), Scalar(45.39)}};       // paper, results section
  PidConfig<Scalar> fes_pid{{Scalar(1.87), Scalar(0.65), Scalar(0.92)}, Scalar(0), Scalar(1)};  // u ∈ [0, 1]
  SchedulerConfig<Scalar> scheduler{};
  TransferPolicy transfer = TransferPolicy::hold;
  MuscleDynamicsParams<Scalar> observer{};  // the controller's copy of T_a, T_f, T_r, μ_min
  std::uint32_t observer_substeps = 10;
  StimulatorParams<Scalar> stimulator{};
  SafetyConfig<Scalar> safety{};
  HandoverConfig<Scalar> handover{};  // instant, no feed-forward: the paper
  // The controller's model of the patient (handover.hpp), the paper plant by
  // default. Not checked by validate() (for flash; the loader checks
  // plant.*, which fills it): a non-finite model makes a blend's or the
  // feed-forward's outputs non-finite, which the supervisor latches.
  PlantParams<Scalar> model{};
  // The fatigue estimator (fatigue_estimator.hpp; issue 15): off by default,
  // the observer's open-loop μ̂ (the paper). On, it runs on `model`, and its
  // μ̂ (and strength) replace the observer's everywhere the controller uses them.
  FatigueEstimatorConfig<Scalar> estimator{};
  // The pulse a current becomes and its limits (stimulation.hpp; issue 22).
  StimulationConfig<Scalar> stimulation{};

  [[nodiscard]] constexpr ParamError reference_in_range() const noexcept;

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!(detail::finite(rate_hz) && rate_hz >= Scalar(kMinRate_hz))) return {"rate_hz", "a rate in [20, 10000] Hz"};
    if (ParamError e = reference.validate(); !e.ok()) return e.in("reference");
    if (ParamError e = motor_pid.validate(); !e.ok()) return e.in("motor_pid");
    if (ParamError e = fes_pid.validate(); !e.ok()) return e.in("fes_pid");
    if (!(fes_pid.output_min >= Scalar(0))) return {"output_min", "FES output limits within [0, 1]", "fes_pid"};
    if (!(fes_pid.output_max <= Scalar(1))) return {"output_max", "FES output limits within [0, 1]", "fes_pid"};
    if (ParamError e = scheduler.validate(); !e.ok()) return e.in("scheduler");
    if (ParamError e = observer.validate(); !e.ok()) return e.in("observer");
    if (!(rate_hz <= Scalar(kMaxRate_hz))) return {"rate_hz", "a rate in [20, 10000] Hz"};
    // observer_substeps is the observer's: section "observer", as in kneectl_params.
    if (observer_substeps == 0 || observer_substeps > kMaxObserverSubsteps)
      return {"substeps", "an integer in [1, 1000000]", "observer"};
    // The observer's RK4 must be stable, or μ̂ goes NaN (a fault, but one a
    // configuration can rule out): h/τ ≤ 2.5 for its fastest time constant,
    // inside classic RK4's real-axis limit of 2.785.
    const Scalar fastest_tau_s = std::min({observer.activation_tau_s, observer.fatigue_tau_s, observer.recovery_tau_s});
    const Scalar substep_s = Scalar(1) / rate_hz / static_cast<Scalar>(observer_substeps);
    if (!(substep_s <= Scalar(2.5) * fastest_tau_s))
      return {"substeps", "enough substeps that 1/(rate_hz * substeps) <= 2.5 x the fastest observer time constant",
              "observer"};
    if (reference.type == ReferenceType::sine && !(reference.frequency_hz <= rate_hz / Scalar(2)))
      return {"reference.frequency_hz", "a frequency <= rate_hz / 2"};
    if (ParamError e = stimulator.validate(); !e.ok()) return e.in("stimulator");
    if (ParamError e = safety.validate(); !e.ok()) return e.in("safety");
    if (ParamError e = handover.validate(); !e.ok()) return e.in("handover");
    if (estimator.enabled) {
      if (!kHasFatigueEstimator)
        return {"enabled", "observer or plant: this build has no estimator (KNEECTL_FATIGUE_ESTIMATOR=0)", "estimator"};
      // The estimator integrates the whole model, so here it must be sound.
      if (ParamError e = estimator.validate(); !e.ok()) return e.in("estimator");
      if (ParamError e = model.shank.validate(); !e.ok()) return e.in("model.shank");
      // d̂ is kept within ±disturbance_limit_Nm (fatigue_estimator.hpp): 0 is no bound.
      if (estimator.disturbance_noise_Nm_per_sqrt_s > Scalar(0) && !(disturbance_limit_Nm(model) > Scalar(0)))
        return {"disturbance_noise_Nm_per_sqrt_s", "0 when the controller's model has no gravity torque (m g l_c = 0)",
                "estimator"};
      if (ParamError e = model.passive.validate(); !e.ok()) return e.in("model.passive");
      if (ParamError e = model.muscle.validate(); !e.ok()) return e.in("model.muscle");
      if (!(substep_s <= Scalar(2.5) * model.muscle.dynamics.activation_tau_s))
        return {"substeps", "enough substeps that 1/(rate_hz * substeps) <= 2.5 x the model's activation_tau_s",
                "observer"};
    }
    // Below the threshold eq 4 cannot produce any current under the cap.
    if (!(safety.max_current_mA >= stimulator.threshold_current_mA))
      return {"max_current_mA", "a current >= the stimulator's threshold_current_mA", "safety"};
    if (ParamError e = stimulation.validate_safety(); !e.ok()) return e.in("stimulation");
    if constexpr (kHasStimulationLimits) {
      if (ParamError e = stimulation.validate(safety.max_current_mA); !e.ok()) return e.in("stimulation");
    } else if (stimulation.max_current_rate_mA_s < std::numeric_limits<Scalar>::infinity()) {
      return {"max_current_rate_mA_s", "unset: this build has no current slew limit (KNEECTL_STIMULATION_LIMITS=0)",
              "stimulation"};
    }
    // The safe state's damper must not drive the knee (kMaxFaultDampingPerInertiaRate);
    // an unusable model inertia refuses any damping.
    const Scalar damping_inertia_kgm2 = std::min(model.shank.inertia_kgm2, Scalar(kMaxDampingInertia_kgm2));  // NaN stays NaN
    if (safety.fault_damping_Nm_s_rad > Scalar(0) &&
        !(safety.fault_damping_Nm_s_rad <= Scalar(kMaxFaultDampingPerInertiaRate) * damping_inertia_kgm2 * rate_hz))
      return {"safety.fault_damping_Nm_s_rad", "at most 0.343 x model inertia x rate_hz (docs/safety.md)"};
    // A reference outside the range of motion drives the knee into the cut for good.
    if (ParamError e = reference_in_range(); !e.ok()) return e;
    return {};
  }
};

// The range-of-motion check on the reference: the lowest and highest angle it
// can ask for must lie in [theta_min, theta_max]. ramp_hold and ramp go from
// 0 to the target, a sine spans offset ± amplitude, a table its points. One
// comparison and one message per type (firmware flash).
template <typename Scalar>
[[nodiscard]] constexpr ParamError ControllerConfig<Scalar>::reference_in_range() const noexcept {
  Scalar lo = Scalar(0), hi = Scalar(0);
  const char* field = "reference.target_rad";
  switch (reference.type) {
    case ReferenceType::ramp_hold:
    case ReferenceType::ramp:
      lo = std::min(Scalar(0), reference.target_rad);
      hi = std::max(Scalar(0), reference.target_rad);
      break;
    case ReferenceType::sine: {
      const Scalar a = reference.amplitude_rad < Scalar(0) ? -reference.amplitude_rad : reference.amplitude_rad;
      lo = reference.offset_rad - a;
      hi = reference.offset_rad + a;
      field = "reference.amplitude_rad";
      break;
    }
    case ReferenceType::table:
      if (reference.table == nullptr) return {};  // reference.validate() refuses it
      lo = hi = reference.table->angle_rad[0];
      for (std::size_t i = 1; i < reference.table->count; ++i) {
        lo = std::min(lo, reference.table->angle_rad[i]);
        hi = std::max(hi, reference.table->angle_rad[i]);
      }
      field = "table_file";
      break;
  }
  if (!(lo >= safety.theta_min_rad && hi <= safety.theta_max_rad)) return {field, "a reference inside [theta_min, theta_max]"};
  return {};
}

template <typename Scalar>
struct Command {
  std::uint64_t tick;
  Scalar reference_rad;
  Scalar error_rad;  // r − θ
  Scalar motor_torque_Nm;
  Scalar u_fes;        // stimulation level, [0, 1]
  Scalar current_mA;   // eq 4, capped; 0 when the stimulator is off
  Scalar fatigue_estimate;  // μ̂ at this tick (before this tick's stimulation)
  Mode mode;
  std::uint64_t stage;
  std::uint32_t status;
  FaultCause fault;  // the latched cause; none while driving
  // σ of μ̂ from the estimator (after this tick's θ); NaN with the observer,
  // which carries no uncertainty (its μ̂ is the model's, right or wrong).
  Scalar fatigue_std;
  // The estimator's unmodelled joint torque d̂ (N·m, issue 24); NaN unless
  // controller.estimator.disturbance_noise_Nm_per_sqrt_s > 0.
  Scalar disturbance_estimate_Nm;
};

// Run state of the controller: a small copyable struct, so a caller can
// snapshot, restore or run several controllers side by side.
template <typename Scalar>
struct ControllerState {
  std::uint64_t tick = 0;
  Scalar previous_error_rad = Scalar(0);
  bool has_previous_error = false;  // D = 0 until there is one (spec §4 step 2)
  Mode mode = Mode::fes;
  Scalar previous_theta_rad = Scalar(0);  // for derivative_on: measurement
  PidState<Scalar> motor_pid{};
  PidState<Scalar> fes_pid{};
  Scalar applied_u_fes = Scalar(0);  // held by the stimulator over missed ticks (fields ordered to fill padding)
  SchedulerState scheduler{};
  FatigueObserverState<Scalar> observer{};
  HandoverState handover{};  // handover.hpp
  SafetyState<Scalar> safety{};
  EstimatorStateOf<Scalar> estimator{};  // used by the estimator source only (fatigue_source.hpp)
};

template <typename Scalar>
class HybridController {
 public:
  // Precondition: config.validate().ok().
  explicit HybridController(const ControllerConfig<Scalar>& config) noexcept
      : config_(config),
        dt_s_(Scalar(1) / config.rate_hz),
        motor_pid_(config.motor_pid),
        fes_pid_(config.fes_pid),
        // The fatigue source is chosen here, once.
        fatigue_(config.estimator.enabled ? FatigueSource::estimator : FatigueSource::observer, config.observer,
                 config.model, config.estimator, dt_s_, config.observer_substeps),
        stimulation_limit_mA_(kHasStimulationLimits ? config.stimulation.max_current_mA()
                                                    : Scalar(kProtocolMaxCurrent_mA)) {
    power_on_reset();
  }

  [[nodiscard]] const ControllerConfig<Scalar>& config() const noexcept { return config_; }
  [[nodiscard]] const ControllerState<Scalar>& state() const noexcept { return state_; }
  // Rolls the run state back to a snapshot. A latched fault survives it, as
  // it survives reset(): a snapshot from before the fault does not clear it.
  void restore(const ControllerState<Scalar>& state) noexcept {
    const FaultCause latched = state_.safety.fault;
    const std::uint64_t latched_tick = state_.safety.fault_tick;
    const StimulatorFault stimulator = state_.safety.stimulator_fault;
    state_ = state;
    if (latched != FaultCause::none && !state_.safety.faulted()) {
      state_.safety.fault = latched;
      state_.safety.fault_tick = latched_tick;
    }
    if (stimulator != StimulatorFault::none && state_.safety.stimulator_fault == StimulatorFault::none) {
      state_.safety.stimulator_fault = stimulator;  // nor does it revive a failed stimulator
      state_.safety.takeover_started = false;
    }
  }

  // Back to tick 0 with the same configuration. A latched fault survives
  // (issue 20): only clear_fault() on a valid sample, or power_on_reset(),
  // ends it; its tick becomes 0, the restart's.
  // A failed stimulator stays failed too (clear_stimulator_fault() ends that).
  void reset() noexcept {
    const FaultCause latched = state_.safety.fault;
    const StimulatorFault stimulator = state_.safety.stimulator_fault;
    power_on_reset();
    SafetySupervisor<Scalar>::latch(state_.safety, latched, 0);
    state_.safety.stimulator_fault = stimulator;
  }

  // reset() that also forgets a latched fault: what construction does. For
  // power-on, or a new simulated run; not for a controller a person depends on.
  void power_on_reset() noexcept {
    state_ = ControllerState<Scalar>{};
    state_.mode = scheduler().initial_mode();
    fatigue_.reset(state_);
  }

  // One control period on a bare angle: no sample counter, no missed ticks,
  // stop not asserted. The scheduler reads the observer's μ̂.
  Command<Scalar> tick(Scalar measured_theta_rad) noexcept { return tick(sample_of(measured_theta_rad)); }

  // One control period with the sensor's counter, missed ticks and the stop input.
  Command<Scalar> tick(const SensorSample<Scalar>& sample) noexcept { return tick_impl(sample, nullptr, {}); }

  // Same, but the scheduler reads `fatigue_for_scheduler` (simulation with
  // controller.fatigue_source: plant). The observer still runs and is reported.
  Command<Scalar> tick(Scalar measured_theta_rad, Scalar fatigue_for_scheduler) noexcept {
    return tick(sample_of(measured_theta_rad), fatigue_for_scheduler);
  }
  Command<Scalar> tick(const SensorSample<Scalar>& sample, Scalar fatigue_for_scheduler) noexcept {
    return tick_impl(sample, &fatigue_for_scheduler, {});
  }

  // scheduler.type open_loop (issue 21): no loop runs; `open` is this
  // tick's current and torque, which the supervisor bounds like any loop's
  // output (caps, range of motion, sample checks, faults). The current
  // becomes u through the controller's eq 4 (u_of_current). Under any
  // other scheduler `open` is ignored; under open_loop, tick() gives 0 mA, 0 N m.
  Command<Scalar> tick_open_loop(const SensorSample<Scalar>& sample, const OpenLoopCommand<Scalar>& open) noexcept {
    return tick_impl(sample, nullptr, open);
  }
  Command<Scalar> tick_open_loop(const SensorSample<Scalar>& sample, Scalar fatigue_for_scheduler,
                                 const OpenLoopCommand<Scalar>& open) noexcept {
    return tick_impl(sample, &fatigue_for_scheduler, open);
  }

  [[nodiscard]] FaultCause fault() const noexcept { return state_.safety.fault; }

  // The stimulator failed (the driver's or the HAL's report; issue 22).
  // Latched until clear_stimulator_fault(); the first cause is kept. The next
  // tick gives 0 mA, and with on_stimulator_fault: motor_takes_over the motor
  // holds the knee from the estimated FES torque (status::degraded); with
  // all_off it latches FaultCause::stimulator, 0 mA and 0 N·m.
  void report_stimulator_fault(StimulatorFault cause) noexcept {
    if (cause == StimulatorFault::none || state_.safety.stimulator_fault != StimulatorFault::none) return;
    state_.safety.stimulator_fault = cause;
    if (config_.stimulation.on_stimulator_fault == StimulatorFaultPolicy::all_off)
      SafetySupervisor<Scalar>::latch(state_.safety, FaultCause::stimulator, state_.tick);
  }
  [[nodiscard]] StimulatorFault stimulator_fault() const noexcept { return state_.safety.stimulator_fault; }
  // Ends a take-over (the stimulator works again): the scheduler may choose
  // FES at its next decision, its loop starting from 0. A latched
  // FaultCause::stimulator is cleared by clear_fault().
  void clear_stimulator_fault() noexcept {
    state_.safety.stimulator_fault = StimulatorFault::none;
    state_.safety.takeover_started = false;
    state_.fes_pid = PidState<Scalar>{};
  }

  // The pulse a command's current becomes (stimulation.hpp).
  [[nodiscard]] BiphasicPulse<Scalar> pulse(const Command<Scalar>& cmd) const noexcept {
    return config_.stimulation.pulse(cmd.current_mA);
  }

  // Latches FaultCause::emergency_stop now; the next tick already commands the safe state.
  void emergency_stop() noexcept { latch_fault(FaultCause::emergency_stop); }

  // Latches `cause` now, unless a fault is latched already (the first cause
  // wins); the next tick commands the safe state. For callers that find a
  // fault outside the tick (the C API's invalid calls, a latch carried over a re-init).
  void latch_fault(FaultCause cause) noexcept { SafetySupervisor<Scalar>::latch(state_.safety, cause, state_.tick); }

  // Leaves the fault state if `sample` is valid (finite, within the range
  // plus margin, stop released); returns none on success, else what blocks
  // it. μ̂ is kept (a tired muscle stays tired). Both loops restart
  // bumplessly: their integrators are set so that, at this sample, each
  // loop's output equals what is applied now, and the derivative starts here.
  FaultCause clear_fault(const SensorSample<Scalar>& sample) noexcept {
    if (!state_.safety.faulted()) return FaultCause::none;
    const StimulatorFault stimulator_fault = state_.safety.stimulator_fault;
    const bool takeover_started = state_.safety.takeover_started;
    const FaultCause blocked = supervisor().clear(state_.safety, sample);
    if (blocked != FaultCause::none) return blocked;
    state_.safety.stimulator_fault = stimulator_fault;  // a sensor clear does not revive the stimulator
    state_.safety.takeover_started = takeover_started;
    const Scalar error_rad = reference_now() - sample.theta_rad;
    start_loop(motor_pid_, state_.motor_pid, state_.safety.applied_torque_Nm, error_rad, Scalar(0), dt_s_);
    start_loop(fes_pid_, state_.fes_pid, Scalar(0), error_rad, Scalar(0), dt_s_);
    state_.previous_error_rad = error_rad;
    state_.previous_theta_rad = sample.theta_rad;
    state_.has_previous_error = true;
    state_.handover.phase = HandoverPhase::none;
    return FaultCause::none;
  }

  // The fatigue estimate μ̂, and a way to seed it (a session resumed after a
  // controller reset). Returns false, changing nothing, unless μ is in
  // [μ_min, 1] and the activation in [0, 1].
  // With the estimator, μ̂ is its estimate, and seeding sets its μ̂ and α̂
  // (taken as known: their variances are zeroed; the strength is kept).
  [[nodiscard]] Scalar fatigue_estimate() const noexcept { return fatigue_.fatigue(state_); }
  bool seed_fatigue_estimate(Scalar fatigue, Scalar activation = Scalar(0)) noexcept {
    if (!(fatigue >= config_.observer.mu_min && fatigue <= Scalar(1) && activation >= Scalar(0) &&
          activation <= Scalar(1)))
      return false;
    fatigue_.seed(state_, fatigue, activation);
    return true;
  }

  // σ of μ̂ (NaN with the observer: it has no uncertainty estimate), and the
  // estimator's strength scale s with its σ (1 and NaN with the observer).
  [[nodiscard]] Scalar fatigue_std() const noexcept { return fatigue_.fatigue_std(state_); }
  [[nodiscard]] Scalar strength_estimate() const noexcept { return fatigue_.strength(state_); }
  [[nodiscard]] Scalar strength_std() const noexcept { return fatigue_.strength_std(state_); }

 private:
  static SensorSample<Scalar> sample_of(Scalar theta_rad) noexcept {
    SensorSample<Scalar> s{};
    s.theta_rad = theta_rad;
    return s;
  }

  // One control period (spec §4), as its stages. `plant_fatigue`, when
  // given, is the μ the scheduler reads this tick (FatigueSource::plant).
  Command<Scalar> tick_impl(const SensorSample<Scalar>& sample, const Scalar* plant_fatigue,
                            const OpenLoopCommand<Scalar>& open) noexcept {
    const SafetySupervisor<Scalar> supervisor = this->supervisor();
    Stage t{};
    t.blend = handover().blend();
    t.open_loop = config_.scheduler.type == SchedulerType::open_loop;
    t.elapsed = SafetySupervisor<Scalar>::elapsed_ticks(sample);
    // 0. missed ticks
    t.dt_s = catch_up(sample, t.elapsed);
    Command<Scalar> cmd{};
    cmd.tick = state_.tick;
    // 1. sample check, reference, error
    check_sample(supervisor, sample, t, cmd);
    // 2. fatigue update
    const Scalar scheduler_fatigue = update_fatigue(supervisor, t.theta_rad, plant_fatigue, cmd);
    // 3. derivatives
    loop_rates(t, cmd.error_rad);
    // 4. mode (scheduler, open-loop table, stimulator take-over)
    t.takeover = motor_takes_over();
    const Mode mode = choose_mode(scheduler_fatigue, open, t, cmd);
    HandoverModel<Scalar> m{};  // the patient model, when a blend, the feed-forward or a take-over asks for it
    if ((t.blend || config_.handover.feedforward || t.takeover) && t.measurement_ok)
      m = model(t.theta_rad, t.theta_rate, cmd, t.blend || t.takeover);
    // 5. a switch of actuator starts the incoming loop
    switch_actuator(mode, m, t, cmd);
    SafeOutput<Scalar> out{};
    if (!state_.safety.faulted()) {
      Scalar torque_Nm = Scalar(0);
      Scalar u_fes = Scalar(0);
      run_loops(supervisor, mode, open, m, t, cmd, torque_Nm, u_fes);  // 6. loops
      hand_over(m, cmd, torque_Nm, u_fes);                             // 7. hand-over
      out = limit(supervisor, torque_Nm, u_fes, t, cmd);               // 8. supervisor
    } else {
      out = supervisor.safe_output(state_.safety);  // faulted: the safe state, nothing integrates
    }
    // 9. command, and the fatigue model follows it
    command(out, t, cmd);
    return cmd;
  }

  // What one tick's stages hand on to the next (tick_impl). Never passed
  // out of line, so it lives in registers.
  struct Stage {
    std::uint32_t elapsed;     // periods since the last tick that ran
    Scalar dt_s;               // their span
    bool blend;                // handover.type blend
    bool open_loop;            // scheduler.type open_loop: a table, not the loops, gives the command
    bool measurement_ok;       // θ finite
    bool takeover;             // a failed stimulator: the motor alone (motor_takes_over)
    Scalar theta_rad;          // the θ the loops use
    Scalar theta_rate;         // dθ/dt, unfiltered (0 without a previous sample)
    Scalar motor_rate;         // each loop's D input
    Scalar fes_rate;
  };

  // 0. Missed ticks: time moves on, and the muscle had the held stimulation
  // (bounded catch-up; more than max_missed_ticks is a fault at the sample
  // check). Returns the span this tick's derivative and integrals cover.
  Scalar catch_up(const SensorSample<Scalar>& sample, std::uint32_t elapsed) noexcept {
    fatigue_.catch_up(state_, std::min(sample.missed_ticks, kMaxCatchUpTicks), state_.safety.applied_torque_Nm,
                      state_.applied_u_fes);
    state_.tick += sample.missed_ticks;
    return sample.missed_ticks == 0 ? dt_s_ : dt_s_ * static_cast<Scalar>(elapsed);
  }

  // 1. The supervisor looks at the sample first, then come the reference
  // (t_k = k / rate, spec §1) and the error. A finite sample's θ is the last
  // fresh one: a repeated counter's own θ never reaches a loop (the
  // supervisor faults it if it differs).
  void check_sample(const SafetySupervisor<Scalar>& supervisor, const SensorSample<Scalar>& sample, Stage& t,
                    Command<Scalar>& cmd) noexcept {
    t.measurement_ok = std::isfinite(sample.theta_rad);
    if (!t.measurement_ok) cmd.status |= status::measurement_not_finite;
    cmd.status |= supervisor.check_sample(state_.safety, sample, state_.tick);
    t.theta_rad = t.measurement_ok ? state_.safety.last_theta_rad : sample.theta_rad;
    cmd.reference_rad = reference_now();
    cmd.error_rad = cmd.reference_rad - t.theta_rad;
  }

  // 2. μ̂ at t_k from the source chosen at configuration (after the sample
  // check, so a faulted sample never reaches the estimator); a non-finite μ̂
  // is a fault. Returns the μ the scheduler reads.
  Scalar update_fatigue(const SafetySupervisor<Scalar>& supervisor, Scalar theta_rad, const Scalar* plant_fatigue,
                        Command<Scalar>& cmd) noexcept {
    const FatigueReading<Scalar> f = fatigue_.read(state_, theta_rad, state_.safety.faulted(), plant_fatigue);
    cmd.fatigue_estimate = f.fatigue;
    cmd.fatigue_std = f.fatigue_std;
    cmd.disturbance_estimate_Nm = f.disturbance_Nm;
    supervisor.check_estimate(state_.safety, cmd.fatigue_estimate, state_.tick);
    return f.for_scheduler;
  }

  // 3. The shared derivative, and each loop's D input (de/dt or −dθ/dt,
  // filtered), which advances every tick, its loop active or not. A bad
  // sample is skipped so it cannot poison the next one.
  void loop_rates(Stage& t, Scalar error_rad) noexcept {
    Scalar error_rate = Scalar(0);
    t.theta_rate = Scalar(0);
    if (t.measurement_ok && state_.has_previous_error) {
      error_rate = (error_rad - state_.previous_error_rad) / t.dt_s;
      t.theta_rate = (t.theta_rad - state_.previous_theta_rad) / t.dt_s;
    }
    t.motor_rate = error_rate;
    t.fes_rate = error_rate;
    if (t.measurement_ok) {
      t.motor_rate = motor_pid_.derivative_rate(state_.motor_pid, error_rate, t.theta_rate, t.dt_s);
      t.fes_rate = fes_pid_.derivative_rate(state_.fes_pid, error_rate, t.theta_rate, t.dt_s);
    }
  }

  // 4. The actuator: the scheduler's (its clock runs on while faulted). An
  // open-loop table that drives the motor and not the muscle reports the
  // motor; a failed stimulator under motor_takes_over leaves the motor
  // alone, whatever the scheduler says.
  Mode choose_mode(Scalar fatigue, const OpenLoopCommand<Scalar>& open, const Stage& t,
                   Command<Scalar>& cmd) noexcept {
    ScheduleDecision decision = scheduler().decide(state_.scheduler, state_.tick, fatigue);
    if (t.open_loop && !(open.current_mA > Scalar(0)) && open.motor_torque_Nm != Scalar(0)) decision.mode = Mode::motor;
    if (t.takeover) {
      decision.mode = Mode::motor;
      cmd.status |= status::degraded;
    }
    cmd.mode = decision.mode;
    cmd.stage = decision.stage;
    return decision.mode;
  }

  // 5. A switch of actuator: the incoming loop takes over by the transfer
  // policy, or a blend (handover.hpp) or a take-over starts it bumplessly
  // from what the knee gets now.
  void switch_actuator(Mode mode, const HandoverModel<Scalar>& m, const Stage& t, Command<Scalar>& cmd) noexcept {
    const bool changed = mode != state_.mode;
    if (changed) {
      cmd.status |= status::mode_changed;
      if (!t.blend && !t.takeover) Pid<Scalar>::transfer(incoming_state(mode), config_.transfer);
      state_.mode = mode;
    }
    if (t.blend && !t.open_loop && !t.takeover) start_handover(changed, m, cmd.error_rad, t);
    if (t.takeover && !state_.safety.takeover_started) start_takeover(m, cmd.error_rad, t.motor_rate, t.dt_s);
  }

  // 6. The leading loop only (nothing integrates while faulted), or the
  // open-loop table's command. Its torque or u, before the supervisor.
  void run_loops(const SafetySupervisor<Scalar>& supervisor, Mode mode, const OpenLoopCommand<Scalar>& open,
                 const HandoverModel<Scalar>& m, const Stage& t, Command<Scalar>& cmd, Scalar& torque_Nm,
                 Scalar& u_fes) noexcept {
    if (t.open_loop) {
      torque_Nm = open.motor_torque_Nm;
      // A failed stimulator gets no current, whatever the table says.
      u_fes = t.takeover ? Scalar(0) : u_of_current(config_.stimulator, open.current_mA);
    } else if (mode == Mode::motor && state_.handover.phase != HandoverPhase::to_fes) {
      // The anti-windup sees the window the supervisor will apply; the
      // supervisor itself applies it (and says so in the status bits).
      const PidTerms<Scalar> y = motor_pid_.update(state_.motor_pid, cmd.error_rad, t.motor_rate, t.dt_s,
                                                   supervisor.torque_window(state_.safety, t.elapsed));
      // A blend's motor gives what the muscle does not (yet, or any more).
      torque_Nm = own_limits(config_.motor_pid, y.unclamped + (m.ff_Nm - m.muscle_Nm));
    } else {
      const PidTerms<Scalar> y =
          fes_pid_.update(state_.fes_pid, cmd.error_rad, t.fes_rate, t.dt_s, supervisor.stimulation_window());
      u_fes = own_limits(config_.fes_pid, y.unclamped + m.ff_u);
      if (y.output != y.unclamped) cmd.status |= status::fes_saturated;
    }
  }

  // 7. During a hand-over both actuators drive: the outgoing one's share
  // fades (handover.hpp).
  void hand_over(const HandoverModel<Scalar>& m, Command<Scalar>& cmd, Scalar& torque_Nm, Scalar& u_fes) noexcept {
    if (state_.handover.phase == HandoverPhase::none) return;
    handover().fade(state_.handover, state_.mode, m, state_.applied_u_fes, torque_Nm, u_fes);
    cmd.status |= status::handover;
  }

  // 8. The supervisor's limits on what the loops ask, then the pulse limits
  // (without them, a failed stimulator's 0 mA is the motor branch's u = 0
  // above; limit_stimulation() only says it again).
  SafeOutput<Scalar> limit(const SafetySupervisor<Scalar>& supervisor, Scalar torque_Nm, Scalar u_fes,
                           const Stage& t, Command<Scalar>& cmd) noexcept {
    SafeOutput<Scalar> out = supervisor.limit(state_.safety, torque_Nm, u_fes, t.theta_rad, t.elapsed, state_.tick);
    if (state_.safety.fault == FaultCause::output_not_finite) cmd.status |= status::output_not_finite;
    if (kHasStimulationLimits && !state_.safety.faulted()) limit_stimulation(out, t.elapsed);
    return out;
  }

  // 9. The command is what the supervisor let through; the derivative's
  // memory takes this sample (a good one only), and the fatigue model
  // follows the commands actually given.
  void command(const SafeOutput<Scalar>& out, const Stage& t, Command<Scalar>& cmd) noexcept {
    if (t.measurement_ok) {
      state_.previous_error_rad = cmd.error_rad;
      state_.previous_theta_rad = t.theta_rad;
      state_.has_previous_error = true;
    }
    cmd.motor_torque_Nm = out.motor_torque_Nm;
    cmd.u_fes = out.u_fes;
    cmd.current_mA = out.current_mA;
    cmd.status |= out.status;
    cmd.fault = state_.safety.fault;
    fatigue_.follow(state_, cmd.motor_torque_Nm, cmd.u_fes);
    state_.applied_u_fes = cmd.u_fes;
    ++state_.tick;
  }

  // The reference at this tick; one out-of-line copy for both callers (firmware flash).
  [[gnu::noinline]] Scalar reference_now() const noexcept {
    return reference_at_tick(config_.reference, state_.tick, config_.rate_hz);
  }

  // The patient model (handover.hpp) at this tick, from the fatigue
  // source's μ̂, α̂ and strength. Out of line (firmware flash): only a blend,
  // the feed-forward or a take-over call it. `muscle`: estimate the
  // muscle's torque too (a blend, a take-over).
  [[gnu::noinline]] HandoverModel<Scalar> model(Scalar theta_rad, Scalar theta_rate, const Command<Scalar>& cmd,
                                                bool muscle) const noexcept {
    return handover_model(config_.model, config_.handover.feedforward, muscle, theta_rad, theta_rate,
                          cmd.reference_rad, cmd.fatigue_estimate, fatigue_.strength(state_),
                          fatigue_.activation(state_));
  }

  // Pid::initialise_output (one call site in tick_impl, for flash).
  [[gnu::noinline]] static void start_loop(const Pid<Scalar>& pid, PidState<Scalar>& state, Scalar target,
                                           Scalar error_rad, Scalar error_rate, Scalar dt_s) noexcept {
    pid.initialise_output(state, target, error_rad, error_rate, dt_s);
  }

  // A blend's start (handover.hpp decides when and which actuator leads):
  // the incoming loop starts from what both actuators give the knee now.
  void start_handover(bool changed, const HandoverModel<Scalar>& m, Scalar error_rad, const Stage& t) noexcept {
    const HandoverPhase phase =
        handover().start(state_.handover, changed, state_.mode, scheduler().ticks_to_forced_fes(state_.tick));
    if (phase == HandoverPhase::none) return;
    const bool motor = phase == HandoverPhase::to_motor;
    start_loop(motor ? motor_pid_ : fes_pid_, motor ? state_.motor_pid : state_.fes_pid,
               Handover<Scalar>::incoming_target(phase, m, state_.safety.applied_torque_Nm), error_rad,
               motor ? t.motor_rate : t.fes_rate, t.dt_s);
  }

  // The first tick of a take-over. As a blend's FES→motor hand-over: the
  // motor loop starts from what both actuators give the knee now (the
  // muscle's part estimated from α̂), and the motor then gives what the
  // decaying muscle no longer does (the model's muscle term in run_loops). No
  // fade: stimulation is 0 at once. Cold and out of line: once per session.
  [[gnu::noinline, gnu::cold]] void start_takeover(const HandoverModel<Scalar>& m, Scalar error_rad, Scalar motor_rate,
                                                   Scalar dt_s) noexcept {
    start_loop(motor_pid_, state_.motor_pid, state_.safety.applied_torque_Nm + m.muscle_Nm - m.ff_Nm, error_rad,
               motor_rate, dt_s);
    state_.handover.phase = HandoverPhase::none;
    state_.safety.takeover_started = true;
  }

  [[nodiscard]] bool motor_takes_over() const noexcept {
    return state_.safety.stimulator_fault != StimulatorFault::none &&
           config_.stimulation.on_stimulator_fault == StimulatorFaultPolicy::motor_takes_over;
  }

  // The pulse limits and the current slew limit after the supervisor's caps
  // (stimulation.hpp); a failed stimulator gets 0 mA whatever was asked.
  [[gnu::noinline]] void limit_stimulation(SafeOutput<Scalar>& out, std::uint32_t elapsed) const noexcept {
    if (state_.safety.stimulator_fault != StimulatorFault::none) {
      out.u_fes = Scalar(0);
      out.current_mA = Scalar(0);
      return;
    }
    if constexpr (kHasStimulationLimits) {
      const StimulationLimiter<Scalar> limiter(config_.stimulation, config_.stimulator, stimulation_limit_mA_, dt_s_);
      const auto limited = limiter.limit(out.u_fes, out.current_mA, state_.applied_u_fes, elapsed);
      out.u_fes = limited.u_fes;
      out.current_mA = limited.current_mA;
      out.status |= limited.status;
    } else {
      static_cast<void>(elapsed);
    }
  }

  [[nodiscard]] PdtScheduler<Scalar> scheduler() const noexcept { return PdtScheduler<Scalar>(config_.scheduler); }
  [[nodiscard]] SafetySupervisor<Scalar> supervisor() const noexcept {
    return SafetySupervisor<Scalar>(config_.safety, config_.stimulator, dt_s_);
  }

  [[nodiscard]] Handover<Scalar> handover() const noexcept { return Handover<Scalar>(config_.handover, config_.rate_hz); }

  PidState<Scalar>& incoming_state(Mode mode) noexcept {
    return mode == Mode::motor ? state_.motor_pid : state_.fes_pid;
  }

  // The PID's own output limits (the FES loop's [0, 1]), as before the
  // supervisor; the supervisor's window is applied by the supervisor.
  static Scalar own_limits(const PidConfig<Scalar>& config, Scalar unclamped) noexcept {
    return std::clamp(unclamped, config.output_min, config.output_max);
  }

  ControllerConfig<Scalar> config_;
  Scalar dt_s_;
  Pid<Scalar> motor_pid_;
  Pid<Scalar> fes_pid_;
  FatigueTracker<Scalar> fatigue_;  // the observer or the estimator, chosen at construction
  Scalar stimulation_limit_mA_;  // StimulationConfig::max_current_mA(), computed once (a square root)
  // The scheduler and the supervisor are built from config_ where they are
  // used (cheap: a copy and one division), so their configs are not held twice.
  ControllerState<Scalar> state_{};
};

}  // namespace kneectl
