// Gain tuning for one PID loop (knee_tune, docs/tuning.md): the paper's method
// (Ghajari et al. 2022, eq 9 and 11: minimise ∫e² dt for each controller),
// run in process on the same ClosedLoop, RK4 stepper and safety supervisor
// as knee_sim, and searched with NLopt's bounded derivative-free BOBYQA.
// Not real-time code.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "kneectl/pid.hpp"
#include "sim/run_metrics.hpp"
#include "config/scenario_config.hpp"

namespace kneectl {

// Which loop is tuned; the scenario is run with the matching single-actuator
// scheduler (motor_only or fes_only) so the other actuator stays off.
enum class TuneLoop : std::uint8_t { motor, fes };
// The figure minimised over the window (RunSummary's integrals, rad-based).
enum class TuneCost : std::uint8_t {
  ise,   // ∫ e² dt (rad²·s), the paper's
  iae,   // ∫ |e| dt (rad·s)
  itae,  // ∫ t |e| dt (rad·s²), t from the run's start
};

[[nodiscard]] const char* to_string(TuneLoop loop) noexcept;
[[nodiscard]] const char* to_string(TuneCost cost) noexcept;
[[nodiscard]] const char* cost_unit(TuneCost cost) noexcept;
// The enum a --loop / --cost word names (to_string's inverse); nullopt for any other word.
[[nodiscard]] std::optional<TuneLoop> tune_loop_named(std::string_view name) noexcept;
[[nodiscard]] std::optional<TuneCost> tune_cost_named(std::string_view name) noexcept;
// The scheduler type's YAML name for the loop ("motor_only" / "fes_only").
[[nodiscard]] const char* scheduler_for(TuneLoop loop) noexcept;

// Ticks with start_s <= t < end_s are scored.
struct TuneWindow {
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();
};

// A run that fails (invalid gains, non-finite state, a safety fault, a
// non-finite figure) scores this much or more: kFailureCost · (2 − the share
// of the run before the failure), so an earlier failure costs more and the
// search still sees a slope. Far above any completed run's cost.
inline constexpr double kFailureCost = 1.0e6;

struct Evaluation {
  double cost = kFailureCost * 2.0;  // always finite
  bool ok = false;                   // completed, no fault, finite cost
  std::string failure;               // why not, when !ok
  RunSummary summary{};
};

// One run of `scenario` (already set up for the loop: its scheduler is the
// loop's) with the loop's gains replaced by `gains`. Never throws for a bad
// run; the cost is finite whatever happens.
[[nodiscard]] Evaluation evaluate_gains(const Scenario& scenario, TuneLoop loop, const PidGains<double>& gains,
                                        TuneCost cost, const TuneWindow& window);

[[nodiscard]] PidGains<double> gains_of(const Scenario& scenario, TuneLoop loop) noexcept;

struct TuneOptions {
  TuneLoop loop = TuneLoop::fes;
  TuneCost cost = TuneCost::ise;
  TuneWindow window{};
  // Objective evaluations of the search (each one run); the start's run is
  // one more. A count, not a clock, so the result is deterministic.
  std::uint32_t max_evaluations = 600;
  // Each gain is searched in [0, upper_factor × its start value] (a start of 0: [0, upper_factor]).
  double upper_factor = 10.0;
};

struct TuneProgress {
  std::uint32_t evaluation = 0;  // 1-based, the start's run included
  PidGains<double> gains{};
  double cost = 0.0;
  double best_cost = 0.0;
  bool improved = false;  // this evaluation is the new best
};

struct TuneResult {
  PidGains<double> start{};
  PidGains<double> best{};
  Evaluation before{};  // at the start gains
  Evaluation after{};   // at the best gains (== before when nothing beat it)
  std::uint32_t evaluations = 0;
  std::string stop_reason;  // NLopt's, in words
};

// Searches the loop's gains from the scenario's own. The result is never
// worse than the start: the best evaluation seen is kept and compared with
// the start's explicitly. Throws only std::bad_alloc.
[[nodiscard]] TuneResult tune_loop(const Scenario& scenario, const TuneOptions& options,
                                   const std::function<void(const TuneProgress&)>& progress = {});

}  // namespace kneectl
