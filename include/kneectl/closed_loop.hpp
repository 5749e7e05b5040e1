// Plant + controller + integrator stepped exactly as spec §6: at tick k the
// controller runs on x_k, one record goes to the caller's sink, then the plant
// advances to t_{k+1} with the commands held. The last tick is recorded but
// not integrated. Real-time safe when the stepper and the sink are.
#pragma once

#include <cstdint>

#include "kneectl/controller.hpp"
#include "kneectl/plant.hpp"
#include "kneectl/rk4.hpp"

namespace kneectl {

// The controller a loop runs (FatigueSource: fatigue_source.hpp):
// `estimator` switches the controller's estimator on
// (ControllerConfig::estimator.enabled); with `plant` the loop hands the
// plant's μ to each tick.
template <typename Scalar>
[[nodiscard]] ControllerConfig<Scalar> controller_for(ControllerConfig<Scalar> c, FatigueSource source) noexcept {
  if (source == FatigueSource::estimator) c.estimator.enabled = true;
  return c;
}

template <typename Scalar>
struct ClosedLoopConfig {
  PlantParams<Scalar> plant{};
  PlantState<Scalar> initial_state = make_plant_state(Scalar(0), Scalar(0), Scalar(0), Scalar(1));
  ControllerConfig<Scalar> controller{};
  FatigueSource fatigue_source = FatigueSource::observer;
  std::uint64_t duration_ticks = 10000;  // N: ticks 0 … N are recorded
  std::uint32_t substeps = 10;           // RK4 steps per tick
  // The patient's eq 4 (plant.stimulator.*, issue 21): its muscle sees the
  // delivered current, u_patient = clamp((I − I_t)/(I_s − I_t), 0, 1). The
  // controller's own eq 4 (controller.stimulator) turned its u into I; when
  // the two are equal that round trip is u itself, which the loop passes
  // unchanged (bit for bit: the paper run keeps its answer file).
  StimulatorParams<Scalar> patient_stimulator{};
  // controller.scheduler.type open_loop: the protocol (not owned; issue 21).
  const OpenLoopTable<Scalar>* open_loop_table = nullptr;
};

// Fixed-step RK4 between ticks (the default integrator).
template <typename Scalar>
struct Rk4Stepper {
  std::uint32_t substeps = 10;

  // Advances x over dt_s with u held. Always succeeds; the loop checks finiteness.
  bool advance(const KneePlant<Scalar>& plant, PlantState<Scalar>& x, const PlantInput<Scalar>& u,
               Scalar dt_s) const noexcept {
    x = rk4_integrate(x, dt_s, substeps, [&plant, &u](const PlantState<Scalar>& s) noexcept {
      return plant.derivative(s, u);
    });
    return true;
  }
};

// What the sink receives once per tick.
template <typename Scalar>
struct TickRecord {
  std::uint64_t tick;
  Scalar t_s;
  PlantState<Scalar> state;  // x_k
  Command<Scalar> command;   // tick k's commands
  TorqueBreakdown<Scalar> torques;  // from x_k and tick k's commands
};

enum class RunStatus : std::uint8_t {
  completed,
  non_finite_state,   // x at failed_tick holds NaN or inf
  integrator_failed,  // the stepper could not reach failed_tick
};

struct RunResult {
  RunStatus status = RunStatus::completed;
  std::uint64_t ticks_recorded = 0;
  std::uint64_t failed_tick = 0;
};

// The sensor, timing and actuator path between plant and controller when
// nothing goes wrong: the sample is θ itself, every tick runs, the commands
// reach the plant unchanged. A fault injector (src/sim/fault_injection.hpp) has
// the same four members.
template <typename Scalar>
struct PerfectPath {
  SensorSample<Scalar> sense(std::uint64_t /*tick*/, const PlantState<Scalar>& x) noexcept {
    SensorSample<Scalar> s{};
    s.theta_rad = x[state_index::theta];
    return s;
  }
  bool skip_tick(std::uint64_t /*tick*/) noexcept { return false; }  // the controller overran
  bool clear_fault_at(std::uint64_t /*tick*/) noexcept { return false; }
  PlantInput<Scalar> actuate(std::uint64_t /*tick*/, const PlantInput<Scalar>& commanded) noexcept {
    return commanded;
  }
};

// The recruitment the patient's muscle gets from tick k's current.
template <typename Scalar>
[[nodiscard]] Scalar patient_u(const ClosedLoopConfig<Scalar>& config, const Command<Scalar>& cmd) noexcept {
  const StimulatorParams<Scalar>& patient = config.patient_stimulator;
  const StimulatorParams<Scalar>& model = config.controller.stimulator;
  if (patient.threshold_current_mA == model.threshold_current_mA &&
      patient.saturation_current_mA == model.saturation_current_mA)
    return cmd.u_fes;
  return u_of_current(patient, cmd.current_mA);
}

// Tick k's controller step on x_k, shared by ClosedLoop::run and the batched
// simulator (src/sim/batch_runner.cpp) so that a sweep row and knee_sim
// cannot drift apart: on a tick the path skips, the controller does not run
// and `cmd` (the previous commands) stays, with its tick set; otherwise the
// controller gets the sample with the ticks missed since its last run. Then
// the path turns the commands into the plant's input.
template <typename Scalar, typename Path>
[[nodiscard]] PlantInput<Scalar> closed_loop_tick(const ClosedLoopConfig<Scalar>& config,
                                                  HybridController<Scalar>& controller, Path& path, std::uint64_t k,
                                                  const PlantState<Scalar>& x, Command<Scalar>& cmd,
                                                  std::uint32_t& missed_ticks) noexcept {
  if (k > 0 && missed_ticks < UINT32_MAX && path.skip_tick(k)) {
    ++missed_ticks;
    cmd.tick = k;
  } else {
    SensorSample<Scalar> sample = path.sense(k, x);
    sample.missed_ticks = missed_ticks;
    missed_ticks = 0;
    if (path.clear_fault_at(k)) static_cast<void>(controller.clear_fault(sample));
    // A path that knows a stimulator (a fault injector, a device driver)
    // reports its faults before the tick that must act on them.
    if constexpr (requires { path.stimulator_fault_at(k); }) {
      const StimulatorFault f = path.stimulator_fault_at(k);
      if (f != StimulatorFault::none) controller.report_stimulator_fault(f);
    }
    if (config.open_loop_table != nullptr) {
      const OpenLoopCommand<Scalar> open = OpenLoopCommand<Scalar>::at(*config.open_loop_table, k);
      cmd = config.fatigue_source == FatigueSource::plant ? controller.tick_open_loop(sample, fatigue_of(x), open)
                                                          : controller.tick_open_loop(sample, open);
    } else {
      cmd = config.fatigue_source == FatigueSource::plant ? controller.tick(sample, fatigue_of(x))
                                                          : controller.tick(sample);
    }
  }
  return path.actuate(k, PlantInput<Scalar>{cmd.motor_torque_Nm, patient_u(config, cmd)});
}

template <typename Scalar>
class ClosedLoop {
 public:
  // Precondition: config.controller.validate().ok(), substeps >= 1.
  explicit ClosedLoop(const ClosedLoopConfig<Scalar>& config) noexcept
      : config_(config), plant_(config.plant), controller_(controller_for(config.controller, config.fatigue_source)) {}

  [[nodiscard]] const ClosedLoopConfig<Scalar>& config() const noexcept { return config_; }
  [[nodiscard]] const KneePlant<Scalar>& plant() const noexcept { return plant_; }
  [[nodiscard]] const HybridController<Scalar>& controller() const noexcept { return controller_; }

  // Runs ticks 0 … duration_ticks from the initial state. Stepper: anything
  // with bool advance(plant, x&, input, dt_s); Sink: callable on TickRecord;
  // Path: the members of PerfectPath. On a skipped tick the controller does
  // not run, the previous commands stay on the plant, and the row records
  // them; the next tick reports the missed ticks to the controller.
  template <typename Stepper, typename Sink, typename Path>
  RunResult run(Stepper& stepper, Sink&& sink, Path& path) noexcept {
    controller_.power_on_reset();  // a new run
    PlantState<Scalar> x = config_.initial_state;
    const Scalar dt_s = Scalar(1) / config_.controller.rate_hz;
    RunResult result{};
    Command<Scalar> cmd{};
    std::uint32_t missed_ticks = 0;
    for (std::uint64_t k = 0; k <= config_.duration_ticks; ++k) {
      if (!x.allFinite()) {
        result.status = RunStatus::non_finite_state;
        result.failed_tick = k;
        return result;
      }
      const PlantInput<Scalar> u = closed_loop_tick(config_, controller_, path, k, x, cmd, missed_ticks);
      sink(TickRecord<Scalar>{k, static_cast<Scalar>(k) / config_.controller.rate_hz, x, cmd, plant_.torques(x)});
      ++result.ticks_recorded;
      if (k == config_.duration_ticks) break;
      if (!stepper.advance(plant_, x, u, dt_s)) {
        result.status = RunStatus::integrator_failed;
        result.failed_tick = k + 1;
        return result;
      }
    }
    return result;
  }

  template <typename Stepper, typename Sink>
  RunResult run(Stepper& stepper, Sink&& sink) noexcept {
    PerfectPath<Scalar> path;
    return run(stepper, static_cast<Sink&&>(sink), path);
  }

  // The default: RK4 with the configured substeps.
  template <typename Sink>
  RunResult run(Sink&& sink) noexcept {
    Rk4Stepper<Scalar> stepper{config_.substeps};
    return run(stepper, static_cast<Sink&&>(sink));
  }

 private:
  ClosedLoopConfig<Scalar> config_;
  KneePlant<Scalar> plant_;
  HybridController<Scalar> controller_;
};

}  // namespace kneectl
