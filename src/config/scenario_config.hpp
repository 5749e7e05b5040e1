// Scenario: everything knee_sim needs to run one simulation, as loaded from a
// YAML file (config_loader.hpp). The physics and the controller live in the
// core's ClosedLoopConfig; the rest is how to integrate and for how long.
// Plain data; not used inside the tick.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/fault_injection.hpp"
#include "kneectl/closed_loop.hpp"

namespace kneectl {

// simulation.integrator (spec §6).
enum class Integrator : std::uint8_t {
  rk4,    // fixed-step classic RK4, simulation.substeps per tick
  cvode,  // SUNDIALS CVODE, re-initialised at every tick
  // RK4 with error-controlled substeps per tick and per scenario, run by the
  // batched simulator (src/sim/batch_runner.hpp, docs/performance.md); the
  // sweeps' default.
  rk4_adaptive,
};

[[nodiscard]] const char* to_string(Integrator integrator) noexcept;
[[nodiscard]] const char* to_string(SchedulerType type) noexcept;
[[nodiscard]] const char* to_string(ReferenceType type) noexcept;
[[nodiscard]] const char* to_string(TransferPolicy policy) noexcept;
[[nodiscard]] const char* to_string(FatigueSource source) noexcept;

// initial_state (spec §3), before it becomes the plant's state vector.
struct InitialState {
  double theta_rad = 0.0;
  double omega_rad_s = 0.0;
  double activation = 0.0;
  double fatigue = 1.0;  // μ
};

struct Scenario {
  std::string source;  // the file it was loaded from, for messages
  ClosedLoopConfig<double> loop{};  // plant, initial state, controller, ticks, RK4 substeps
  Integrator integrator = Integrator::rk4;
  double cvode_rtol = 1e-10;  // spec §7 default
  double cvode_atol = 1e-12;  // spec §7 default
  std::optional<std::uint64_t> cvode_max_steps;  // internal steps per tick (CVODE mxstep); unset: CVODE's 500
  double duration_s = 100.0;  // = loop.duration_ticks / rate_hz
  double rate_hz = 100.0;     // = loop.controller.rate_hz
  // As given, in seconds; the loader turns them into loop.controller.scheduler's ticks.
  double scheduler_dwell_s = 10.0;
  double scheduler_period_s = 20.0;
  InitialState initial{};  // = loop.initial_state
  // plant.stimulator.*: the patient's eq 4 (= loop.patient_stimulator: its
  // muscle sees the delivered current); the controller's own eq 4
  // (loop.controller.stimulator, controller.model.stimulator.*) defaults to it.
  StimulatorParams<double> plant_stimulator{};
  // The faults: block, its times in seconds as given; the loader turns them
  // into `faults`' ticks.
  struct FaultSeconds {
    std::optional<double> stuck_from_s, frozen_from_s, dropout_from_s, spike_at_s, missed_from_s, clear_fault_at_s;
    std::optional<double> electrode_error_at_s, link_lost_at_s;  // faults.stimulator.*
    double dropout_s = 0.0;
    double fes_delay_s = 0.0;
    double disturbance_from_s = 0.0;
  } fault_s{};
  FaultConfig faults{};
  [[nodiscard]] bool has_faults() const noexcept;
  // controller.reference.table_file as given, and the points read from it
  // (loop.controller.reference.table points here; shared, so copies of the
  // Scenario keep a valid table).
  std::string reference_table_file;
  std::shared_ptr<const ReferenceTable<double>> reference_table;
  // controller.open_loop.table_file as given, and its rows
  // (loop.controller.scheduler.open_loop_table points here; issue 21).
  std::string open_loop_table_file;
  std::shared_ptr<const OpenLoopTable<double>> open_loop_table;
  // One line each, e.g. `paper.yaml:53: controller.robot_pid: deprecated alias
  // of controller.motor_pid`; knee_sim prints them on stderr.
  std::vector<std::string> warnings;

  // The ramp of the reference ends here (0 when it has none): the metrics
  // report the largest error after it.
  [[nodiscard]] double reference_settled_s() const noexcept;
};

}  // namespace kneectl
