// Fault injection for knee_sim (the `faults:` block, docs/safety.md): what can
// go wrong between the simulated knee and the controller, seeded and
// deterministic. It has the members of kneectl::PerfectPath, so ClosedLoop
// runs it in place of the perfect sensor and actuators. Simulation only: it
// allocates at construction (the delay line) and draws random numbers.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace kneectl {

// Ticks are counted from 0 at t = 0; "never" is an empty optional.
struct FaultConfig {
  std::uint64_t seed = 0;
  double noise_rad = 0.0;         // Gaussian sensor noise, standard deviation
  double quantisation_rad = 0.0;  // encoder resolution; 0 = exact
  std::optional<std::uint64_t> stuck_from_tick;   // θ reads its last value, counter still advancing
  std::optional<std::uint64_t> frozen_from_tick;  // the whole sample repeats: value and counter
  std::optional<std::uint64_t> dropout_from_tick;  // θ reads NaN …
  std::uint64_t dropout_ticks = 0;                 // … for this many ticks
  std::optional<std::uint64_t> spike_tick;  // one sample off by spike_rad
  double spike_rad = 0.0;
  std::optional<std::uint64_t> missed_from_tick;  // the controller does not run …
  std::uint64_t missed_ticks = 0;                  // … for this many ticks in a row
  std::uint64_t fes_delay_ticks = 0;               // electromechanical delay of the stimulation
  double disturbance_Nm = 0.0;                      // external torque on the knee …
  std::uint64_t disturbance_from_tick = 0;          // … from this tick on
  std::optional<std::uint64_t> clear_fault_tick;   // clear_fault() is called before this tick
  // The stimulator (issue 22): from this tick no stimulation reaches the
  // muscle, and the fault is reported to the controller before the tick.
  std::optional<std::uint64_t> electrode_error_tick;
  std::optional<std::uint64_t> link_lost_tick;

  // The most ticks of delay the delay line holds (1 s at 100 Hz).
  static constexpr std::uint64_t kMaxDelayTicks = 100;
};

class FaultInjector {
 public:
  explicit FaultInjector(const FaultConfig& config);

  SensorSample<double> sense(std::uint64_t tick, const PlantState<double>& x) noexcept;
  bool skip_tick(std::uint64_t tick) noexcept;
  bool clear_fault_at(std::uint64_t tick) noexcept;
  StimulatorFault stimulator_fault_at(std::uint64_t tick) noexcept;
  PlantInput<double> actuate(std::uint64_t tick, const PlantInput<double>& commanded) noexcept;

 private:
  double gaussian() noexcept;
  bool stimulator_off(std::uint64_t tick) const noexcept;

  FaultConfig c_;
  std::uint64_t rng_state_;
  std::optional<double> spare_normal_;  // Box–Muller gives two at a time
  SensorSample<double> last_{};         // the last sample handed out
  bool have_last_ = false;
  std::vector<double> u_delay_line_;  // the last fes_delay_ticks commands, oldest first out
  std::size_t delay_head_ = 0;
};

}  // namespace kneectl
