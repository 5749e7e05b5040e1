// Scenario: everything knee_sim needs to run one simulation, as loaded from a
// YAML file (config_loader.hpp). The physics and the controller live in the
// core's ClosedLoopConfig; the rest is how to integrate and for how long.
// Plain data; not used inside the tick.
#pragma once

#include <cstdint>
#include <string>

#include "kneectl/closed_loop.hpp"

namespace kneectl {

// simulation.integrator (spec §6).
enum class Integrator : std::uint8_t {
  rk4,    // fixed-step classic RK4, simulation.substeps per tick
  cvode,  // SUNDIALS CVODE, re-initialised at every tick
};

[[nodiscard]] const char* to_string(Integrator integrator) noexcept;
[[nodiscard]] const char* to_string(SchedulerType type) noexcept;
[[nodiscard]] const char* to_string(ReferenceType type) noexcept;
[[nodiscard]] const char* to_string(TransferPolicy policy) noexcept;
[[nodiscard]] const char* to_string(FatigueSource source) noexcept;

struct Scenario {
  std::string source;  // the file it was loaded from, for messages
  ClosedLoopConfig<double> loop{};  // plant, initial state, controller, ticks, RK4 substeps
  Integrator integrator = Integrator::rk4;
  double cvode_rtol = 1e-10;  // spec §7 default
  double cvode_atol = 1e-12;  // spec §7 default
  std::uint64_t cvode_max_steps = 0;  // internal steps per tick (CVODE mxstep); 0 = unset, CVODE's 500
  double duration_s = 100.0;  // = loop.duration_ticks / rate_hz
  double rate_hz = 100.0;     // = loop.controller.rate_hz

  // The ramp of the reference ends here (0 when it has none): the metrics
  // report the largest error after it.
  [[nodiscard]] double reference_settled_s() const noexcept;
};

}  // namespace kneectl
