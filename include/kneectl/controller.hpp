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

#include "kneectl/fatigue_estimator.hpp"
#include "kneectl/fatigue_observer.hpp"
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
    if (ParamError e = reference.validate(); !e.ok()) return e;
    if (ParamError e = motor_pid.validate(); !e.ok()) return e;
    if (ParamError e = fes_pid.validate(); !e.ok()) return e;
    if (!(fes_pid.output_min >= Scalar(0) && fes_pid.output_max <= Scalar(1)))
      return {"fes_pid.output_min", "FES output limits within [0, 1]"};
    if (ParamError e = scheduler.validate(); !e.ok()) return e;
    if (ParamError e = observer.validate(); !e.ok()) return e;
    if (!(rate_hz <= Scalar(kMaxRate_hz))) return {"rate_hz", "a rate in [20, 10000] Hz"};
    if (observer_substeps == 0 || observer_substeps > kMaxObserverSubsteps)
      return {"substeps", "an integer in [1, 1000000]"};
    // The observer's RK4 must be stable, or μ̂ goes NaN (a fault, but one a
    // configuration can rule out): h/τ ≤ 2.5 for its fastest time constant,
    // inside classic RK4's real-axis limit of 2.785.
    const Scalar fastest_tau_s = std::min({observer.activation_tau_s, observer.fatigue_tau_s, observer.recovery_tau_s});
    const Scalar substep_s = Scalar(1) / rate_hz / static_cast<Scalar>(observer_substeps);
    if (!(substep_s <= Scalar(2.5) * fastest_tau_s))
      return {"substeps", "enough substeps that 1/(rate_hz * substeps) <= 2.5 x the fastest observer time constant"};
    if (reference.type == ReferenceType::sine && !(reference.frequency_hz <= rate_hz / Scalar(2)))
      return {"reference.frequency_hz", "a frequency <= rate_hz / 2"};
    if (ParamError e = stimulator.validate(); !e.ok()) return e;
    if (ParamError e = safety.validate(); !e.ok()) return e;
    if (ParamError e = handover.validate(); !e.ok()) return e;
    if (estimator.enabled) {
      if (!kHasFatigueEstimator)
        return {"fatigue_source", "observer or plant: this build has no estimator (KNEECTL_FATIGUE_ESTIMATOR=0)"};
      // The estimator integrates the whole model, so here it must be sound.
      if (ParamError e = estimator.validate(); !e.ok()) return e;
      if (ParamError e = model.shank.validate(); !e.ok()) return e;
      if (ParamError e = model.passive.validate(); !e.ok()) return e;
      if (ParamError e = model.muscle.validate(); !e.ok()) return e;
      if (!(substep_s <= Scalar(2.5) * model.muscle.dynamics.activation_tau_s))
        return {"substeps", "enough substeps that 1/(rate_hz * substeps) <= 2.5 x the model's activation_tau_s"};
    }
    // Below the threshold eq 4 cannot produce any current under the cap.
    if (!(safety.max_current_mA >= stimulator.threshold_current_mA))
      return {"max_current_mA", "a current >= the stimulator's threshold_current_mA"};
    if (ParamError e = stimulation.validate_safety(); !e.ok()) return e;
    if constexpr (kHasStimulationLimits) {
      if (ParamError e = stimulation.validate(safety.max_current_mA); !e.ok()) return e;
    } else if (stimulation.max_current_rate_mA_s < std::numeric_limits<Scalar>::infinity()) {
      return {"max_current_rate_mA_s", "unset: this build has no current slew limit (KNEECTL_STIMULATION_LIMITS=0)"};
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
};

// Run state of the controller: a small copyable struct, so a caller can
// snapshot, restore or run several controllers side by side.
template <typename Scalar>
struct ControllerState {
  std::uint64_t tick = 0;
  Scalar previous_error_rad = Scalar(0);
  bool has_previous_error = false;  // D = 0 until there is one (spec §4 step 2)
  Mode mode = Mode::fes;
  HandoverPhase handover = HandoverPhase::none;  // (fields ordered to fill padding)
  Scalar previous_theta_rad = Scalar(0);  // for derivative_on: measurement
  PidState<Scalar> motor_pid{};
  PidState<Scalar> fes_pid{};
  SchedulerState scheduler{};
  FatigueObserverState<Scalar> observer{};
  Scalar applied_u_fes = Scalar(0);  // held by the stimulator over missed ticks
  std::uint32_t handover_ticks_left = 0;  // of a blend's fade
  SafetyState<Scalar> safety{};
  EstimatorStateOf<Scalar> estimator{};  // used with config.estimator.enabled only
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
        observer_(config.observer, dt_s_, config.observer_substeps),
        estimator_(config.model, config.estimator, dt_s_, config.observer_substeps),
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
    estimator_.reset(state_.estimator);
  }

  // One control period on a bare angle: no sample counter, no missed ticks,
  // stop not asserted. The scheduler reads the observer's μ̂.
  Command<Scalar> tick(Scalar measured_theta_rad) noexcept { return tick(sample_of(measured_theta_rad)); }

  // One control period with the sensor's counter, missed ticks and the stop input.
  Command<Scalar> tick(const SensorSample<Scalar>& sample) noexcept { return tick_impl(sample, false, Scalar(0), {}); }

  // Same, but the scheduler reads `fatigue_for_scheduler` (simulation with
  // controller.fatigue_source: plant). The observer still runs and is reported.
  Command<Scalar> tick(Scalar measured_theta_rad, Scalar fatigue_for_scheduler) noexcept {
    return tick(sample_of(measured_theta_rad), fatigue_for_scheduler);
  }
  Command<Scalar> tick(const SensorSample<Scalar>& sample, Scalar fatigue_for_scheduler) noexcept {
    return tick_impl(sample, true, fatigue_for_scheduler, {});
  }

  // scheduler.type open_loop (issue 21): no loop runs; `open` is this
  // tick's current and torque, which the supervisor bounds like any loop's
  // output (caps, range of motion, sample checks, faults). The current
  // becomes u through the controller's eq 4 (u_of_current). Under any
  // other scheduler `open` is ignored; under open_loop, tick() gives 0 mA, 0 N m.
  Command<Scalar> tick_open_loop(const SensorSample<Scalar>& sample, const OpenLoopCommand<Scalar>& open) noexcept {
    return tick_impl(sample, false, Scalar(0), open);
  }
  Command<Scalar> tick_open_loop(const SensorSample<Scalar>& sample, Scalar fatigue_for_scheduler,
                                 const OpenLoopCommand<Scalar>& open) noexcept {
    return tick_impl(sample, true, fatigue_for_scheduler, open);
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
    state_.handover = HandoverPhase::none;
    return FaultCause::none;
  }

  // The fatigue estimate μ̂, and a way to seed it (a session resumed after a
  // controller reset). Returns false, changing nothing, unless μ is in
  // [μ_min, 1] and the activation in [0, 1].
  // With the estimator, μ̂ is its estimate, and seeding sets its μ̂ and α̂
  // (taken as known: their variances are zeroed; the strength is kept).
  [[nodiscard]] Scalar fatigue_estimate() const noexcept {
    return config_.estimator.enabled ? state_.estimator.fatigue() : state_.observer.fatigue();
  }
  bool seed_fatigue_estimate(Scalar fatigue, Scalar activation = Scalar(0)) noexcept {
    if (!(fatigue >= config_.observer.mu_min && fatigue <= Scalar(1) && activation >= Scalar(0) &&
          activation <= Scalar(1)))
      return false;
    state_.observer.fatigue_deficit = Scalar(1) - fatigue;
    state_.observer.activation = activation;
    estimator_.seed(state_.estimator, fatigue, activation);
    return true;
  }

  // σ of μ̂ (NaN with the observer: it has no uncertainty estimate), and the
  // estimator's strength scale s with its σ (1 and NaN with the observer).
  [[nodiscard]] Scalar fatigue_std() const noexcept {
    return config_.estimator.enabled ? state_.estimator.fatigue_std() : std::numeric_limits<Scalar>::quiet_NaN();
  }
  [[nodiscard]] Scalar strength_estimate() const noexcept {
    return config_.estimator.enabled ? state_.estimator.strength() : Scalar(1);
  }
  [[nodiscard]] Scalar strength_std() const noexcept {
    return config_.estimator.enabled ? state_.estimator.strength_std() : std::numeric_limits<Scalar>::quiet_NaN();
  }

 private:
  static SensorSample<Scalar> sample_of(Scalar theta_rad) noexcept {
    SensorSample<Scalar> s{};
    s.theta_rad = theta_rad;
    return s;
  }

  Command<Scalar> tick_impl(const SensorSample<Scalar>& sample, bool external_fatigue, Scalar fatigue_for_scheduler,
                            const OpenLoopCommand<Scalar>& open) noexcept {
    // 0. missed ticks: time moves on, and the muscle had the held stimulation
    // (bounded catch-up; more than max_missed_ticks is a fault below).
    const std::uint32_t elapsed = SafetySupervisor<Scalar>::elapsed_ticks(sample);
    const std::uint32_t catch_up = std::min(sample.missed_ticks, kMaxCatchUpTicks);
    if (config_.estimator.enabled) {
      // The plant had the held commands over the missed periods (one
      // prediction over the whole span, bounded like the observer's).
      if (catch_up > 0)
        estimator_.predict(state_.estimator, state_.safety.applied_torque_Nm, state_.applied_u_fes, catch_up);
    } else {
      for (std::uint32_t i = 0; i < catch_up; ++i) advance_observer(state_.applied_u_fes);
    }
    state_.tick += sample.missed_ticks;
    const Scalar dt_s = sample.missed_ticks == 0 ? dt_s_ : dt_s_ * static_cast<Scalar>(elapsed);

    const SafetySupervisor<Scalar> supervisor = this->supervisor();
    const bool blend = config_.handover.type == HandoverType::blend;
    Command<Scalar> cmd{};
    cmd.tick = state_.tick;

    // 1. the supervisor looks at the sample first; then reference and error.
    //    A finite sample's θ is the last fresh one: a repeated counter's own
    //    θ never reaches a loop (the supervisor faults it if it differs).
    const bool measurement_ok = std::isfinite(sample.theta_rad);
    if (!measurement_ok) cmd.status |= status::measurement_not_finite;
    cmd.status |= supervisor.check_sample(state_.safety, sample, state_.tick);
    const Scalar theta_rad = measurement_ok ? state_.safety.last_theta_rad : sample.theta_rad;
    cmd.reference_rad = reference_now();  // t_k = k / rate (spec §1)
    cmd.error_rad = cmd.reference_rad - theta_rad;
    if (config_.estimator.enabled) {
      // μ̂ at t_k with θ_k taken in, unless a fault is latched (a sample the
      // supervisor faults, a spike or a stale counter, must not reach the
      // filter; while faulted it only predicts). Any non-finite number in the estimate or its
      // covariance shows as a NaN μ̂, which the supervisor latches.
      if (!state_.safety.faulted()) estimator_.correct(state_.estimator, theta_rad);
      const bool finite = state_.estimator.finite();
      cmd.fatigue_estimate = finite ? state_.estimator.fatigue() : std::numeric_limits<Scalar>::quiet_NaN();
      cmd.fatigue_std = finite ? state_.estimator.fatigue_std() : std::numeric_limits<Scalar>::quiet_NaN();
    } else {
      cmd.fatigue_estimate = state_.observer.fatigue();
      cmd.fatigue_std = std::numeric_limits<Scalar>::quiet_NaN();
    }
    if (!external_fatigue) fatigue_for_scheduler = cmd.fatigue_estimate;
    supervisor.check_estimate(state_.safety, cmd.fatigue_estimate, state_.tick);

    // 2. shared derivative; a bad sample is skipped so it cannot poison the next one.
    //    Each loop's D input (de/dt or −dθ/dt, filtered) advances every tick, active or not.
    Scalar error_rate = Scalar(0), theta_rate = Scalar(0);
    if (measurement_ok && state_.has_previous_error) {
      error_rate = (cmd.error_rad - state_.previous_error_rad) / dt_s;
      theta_rate = (theta_rad - state_.previous_theta_rad) / dt_s;
    }
    Scalar motor_rate = error_rate, fes_rate = error_rate;
    if (measurement_ok) {
      motor_rate = motor_pid_.derivative_rate(state_.motor_pid, error_rate, theta_rate, dt_s);
      fes_rate = fes_pid_.derivative_rate(state_.fes_pid, error_rate, theta_rate, dt_s);
    }

    // 3. scheduler (time runs on while faulted)
    ScheduleDecision decision = scheduler().decide(state_.scheduler, state_.tick, fatigue_for_scheduler);
    const bool open_loop = config_.scheduler.type == SchedulerType::open_loop;
    // Reported only: the motor when the table drives the motor and not the muscle.
    if (open_loop && !(open.current_mA > Scalar(0)) && open.motor_torque_Nm != Scalar(0)) decision.mode = Mode::motor;
    // A failed stimulator under motor_takes_over: the motor alone, whatever
    // the scheduler says (its clock runs on).
    const bool takeover = motor_takes_over();
    if (takeover) {
      decision.mode = Mode::motor;
      cmd.status |= status::degraded;
    }
    cmd.mode = decision.mode;
    cmd.stage = decision.stage;

    // The patient model (handover.hpp), only when a blend or the
    // feed-forward asks for it: N·m per unit u at this θ, θ̇ and μ̂, the
    // muscle's estimated torque (observer's α̂) and the feed-forward.
    Model m{};
    if ((blend || config_.handover.feedforward || takeover) && measurement_ok)
      m = model(theta_rad, theta_rate, cmd, blend || takeover);

    // 4. transfer on the incoming loop; a blend starts it bumplessly instead
    const bool changed = decision.mode != state_.mode;
    if (changed) {
      cmd.status |= status::mode_changed;
      if (!blend && !takeover) Pid<Scalar>::transfer(incoming_state(decision.mode), config_.transfer);
      state_.mode = decision.mode;
    }
    if (blend && !open_loop && !takeover) start_handover(changed, m, cmd.error_rad, motor_rate, fes_rate, dt_s);
    if (takeover && !state_.safety.takeover_started) start_takeover(m, cmd.error_rad, motor_rate, dt_s);

    // 5. the leading loop only (both during a blend), then the supervisor's
    // limits; nothing integrates while faulted
    SafeOutput<Scalar> out{};
    if (!state_.safety.faulted()) {
      Scalar torque_Nm = Scalar(0);
      Scalar u_fes = Scalar(0);
      if (open_loop) {
        torque_Nm = open.motor_torque_Nm;
        // A failed stimulator gets no current, whatever the table says.
        u_fes = takeover ? Scalar(0) : u_of_current(config_.stimulator, open.current_mA);
      } else if (decision.mode == Mode::motor && state_.handover != HandoverPhase::to_fes) {
        // The anti-windup sees the window the supervisor will apply; the
        // supervisor itself applies it (and says so in the status bits).
        const PidTerms<Scalar> y = motor_pid_.update(state_.motor_pid, cmd.error_rad, motor_rate, dt_s,
                                                     supervisor.torque_window(state_.safety, elapsed));
        // A blend's motor gives what the muscle does not (yet, or any more).
        torque_Nm = own_limits(config_.motor_pid, y.unclamped + (m.ff_Nm - m.muscle_Nm));
      } else {
        const PidTerms<Scalar> y =
            fes_pid_.update(state_.fes_pid, cmd.error_rad, fes_rate, dt_s, supervisor.stimulation_window());
        u_fes = own_limits(config_.fes_pid, y.unclamped + m.ff_u);
        if (y.output != y.unclamped) cmd.status |= status::fes_saturated;
      }
      if (state_.handover != HandoverPhase::none) {
        fade_outgoing(m, torque_Nm, u_fes);
        cmd.status |= status::handover;
      }
      out = supervisor.limit(state_.safety, torque_Nm, u_fes, theta_rad, elapsed, state_.tick);
      if (state_.safety.fault == FaultCause::output_not_finite) cmd.status |= status::output_not_finite;
      // (Without the limits, a failed stimulator's 0 mA is the motor branch's
      // u = 0 above; limit_stimulation() only says it again.)
      if (kHasStimulationLimits && !state_.safety.faulted()) limit_stimulation(out, elapsed);
    } else {
      out = supervisor.safe_output(state_.safety);
    }
    if (measurement_ok) {
      state_.previous_error_rad = cmd.error_rad;
      state_.previous_theta_rad = theta_rad;
      state_.has_previous_error = true;
    }
    cmd.motor_torque_Nm = out.motor_torque_Nm;
    cmd.u_fes = out.u_fes;
    cmd.current_mA = out.current_mA;
    cmd.status |= out.status;
    cmd.fault = state_.safety.fault;

    // 6. the observer (or the estimator) follows the commands actually given
    if (config_.estimator.enabled) estimator_.predict(state_.estimator, cmd.motor_torque_Nm, cmd.u_fes);
    else advance_observer(cmd.u_fes);
    state_.applied_u_fes = cmd.u_fes;
    ++state_.tick;
    return cmd;
  }

  // The reference at this tick; one out-of-line copy for both callers (firmware flash).
  [[gnu::noinline]] Scalar reference_now() const noexcept {
    return reference_at_tick(config_.reference, state_.tick, config_.rate_hz);
  }

  // One call site for the observer's RK4 (it is the tick's largest part), so
  // the missed-tick catch-up does not inline a second copy into firmware flash.
  [[gnu::noinline]] void advance_observer(Scalar u_fes) noexcept { observer_.advance(state_.observer, u_fes); }


  // The patient model's figures for one tick (see tick_impl).
  struct Model {
    Scalar per_u_Nm, inv_per_u, muscle_Nm, ff_Nm, ff_u;
  };
  // Out of line (firmware flash): only a blend, the feed-forward or a take-over call it.
  // `muscle`: estimate the muscle's torque too (a blend, a take-over).
  [[gnu::noinline]] Model model(Scalar theta_rad, Scalar theta_rate, const Command<Scalar>& cmd,
                                bool muscle) const noexcept {
    Model m{};
    // The estimator's patient is s times the model's, its α̂ its own.
    const bool estimated = config_.estimator.enabled;
    m.per_u_Nm = muscle_torque_per_activation(config_.model, theta_rad, theta_rate) * cmd.fatigue_estimate;
    if (estimated) m.per_u_Nm *= state_.estimator.strength();
    if (m.per_u_Nm > Scalar(1e-3)) m.inv_per_u = Scalar(1) / m.per_u_Nm;
    if (muscle)
      m.muscle_Nm = m.per_u_Nm * (estimated ? state_.estimator.activation() : state_.observer.activation);
    if (config_.handover.feedforward) {
      m.ff_Nm = holding_torque_Nm(config_.model, cmd.reference_rad);
      m.ff_u = m.ff_Nm * m.inv_per_u;
    }
    return m;
  }

  // Pid::initialise_output (one call site in tick_impl, for flash).
  [[gnu::noinline]] static void start_loop(const Pid<Scalar>& pid, PidState<Scalar>& state, Scalar target,
                                           Scalar error_rad, Scalar error_rate, Scalar dt_s) noexcept {
    pid.initialise_output(state, target, error_rad, error_rate, dt_s);
  }

  // Step 4 of a blend (docs/model.md section 10). What both actuators give the knee
  // now, estimated, is what the incoming loop starts from (bumpless; the FES
  // loop's part is clamped to its [0, 1] first).
  void start_handover(bool changed, const Model& m, Scalar error_rad, Scalar motor_rate, Scalar fes_rate,
                      Scalar dt_s) noexcept {
    const Scalar total_Nm = state_.safety.applied_torque_Nm + m.muscle_Nm;
    const bool to_motor = changed && state_.mode == Mode::motor;  // FES→motor (fatigue): at once, the stimulation fades
    if (changed) state_.handover_ticks_left = ticks_of(config_.handover.fade_s);
    // Motor→FES: preactivate_s before a boundary that ends a motor phase, or
    // at the switch; a pre-activation's FES loop carries on through the switch.
    const std::uint64_t to_boundary = scheduler().ticks_to_forced_fes(state_.tick);
    const bool to_fes = state_.handover != HandoverPhase::to_fes &&
                        (changed || (state_.mode == Mode::motor && to_boundary > 0 &&
                                     to_boundary <= ticks_of(config_.handover.preactivate_s)));
    if (!to_motor && !to_fes) return;
    const bool motor = to_motor;
    start_loop(motor ? motor_pid_ : fes_pid_, motor ? state_.motor_pid : state_.fes_pid,
               motor ? total_Nm - m.ff_Nm : total_Nm * m.inv_per_u - m.ff_u, error_rad, motor ? motor_rate : fes_rate,
               dt_s);
    state_.handover = motor ? HandoverPhase::to_motor : HandoverPhase::to_fes;
  }

  // Step 5 of a blend: the outgoing actuator's share, weight 1 during
  // pre-activation and (F − k)/F at the switch + k ticks (F = fade ticks);
  // at weight 0 the hand-over is over.
  void fade_outgoing(const Model& m, Scalar& torque_Nm, Scalar& u_fes) noexcept {
    const std::uint32_t fade_ticks = ticks_of(config_.handover.fade_s);
    const Scalar left = static_cast<Scalar>(state_.handover_ticks_left);
    if (state_.handover == HandoverPhase::to_fes) {
      // The motor fills the muscle's activation lag: u·(N·m per u) − τ̂_ke.
      const Scalar weight = state_.mode == Mode::motor ? Scalar(1)
                            : fade_ticks > 0          ? left / static_cast<Scalar>(fade_ticks)
                                                      : Scalar(0);
      torque_Nm = weight * (u_fes * m.per_u_Nm - m.muscle_Nm);
      if (state_.mode == Mode::motor) return;  // pre-activation: the fade has not begun
    } else {
      // u_{S+k} = u_{S−1} (F − k)/F, as a ratio of the last applied u.
      u_fes = state_.handover_ticks_left >= fade_ticks ? (fade_ticks > 0 ? state_.applied_u_fes : Scalar(0))
                                                       : state_.applied_u_fes * left / (left + Scalar(1));
    }
    if (state_.handover_ticks_left == 0) state_.handover = HandoverPhase::none;
    else --state_.handover_ticks_left;
  }

  // The first tick of a take-over. As a blend's FES→motor hand-over: the
  // motor loop starts from what both actuators give the knee now (the
  // muscle's part estimated from α̂), and the motor then gives what the
  // decaying muscle no longer does (the model's muscle term in step 5). No
  // fade: stimulation is 0 at once. Cold and out of line: once per session.
  [[gnu::noinline, gnu::cold]] void start_takeover(const Model& m, Scalar error_rad, Scalar motor_rate,
                                                   Scalar dt_s) noexcept {
    start_loop(motor_pid_, state_.motor_pid, state_.safety.applied_torque_Nm + m.muscle_Nm - m.ff_Nm, error_rad,
               motor_rate, dt_s);
    state_.handover = HandoverPhase::none;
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

  // Whole ticks of a window in seconds (validated to [0, 60] s), rounded.
  [[nodiscard]] std::uint32_t ticks_of(Scalar seconds) const noexcept {
    return static_cast<std::uint32_t>(seconds * config_.rate_hz + Scalar(0.5));
  }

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
  FatigueObserver<Scalar> observer_;
  EstimatorOf<Scalar> estimator_;
  Scalar stimulation_limit_mA_;  // StimulationConfig::max_current_mA(), computed once (a square root)
  // The scheduler and the supervisor are built from config_ where they are
  // used (cheap: a copy and one division), so their configs are not held twice.
  ControllerState<Scalar> state_{};
};

}  // namespace kneectl
