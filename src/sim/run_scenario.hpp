// The run pipeline, written once: a loaded Scenario runs on the integrator it
// names (simulation.integrator: RK4, or CVODE with its tolerances), on its
// fault path (the faults: block's injector, or the perfect sensor and
// actuators of the paper run), and every tick's record goes to one sink.
// knee_sim, knee_sweep, knee_tune, knee_fit and the Python module call
// run_scenario(); knee_rt, which paces the same loop in real time, takes the
// fault path from with_fault_path(). The summary figures come from a
// RunMetrics the sink feeds (run_metrics.hpp). Not real-time code.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "sim/cvode_stepper.hpp"
#include "sim/fault_injection.hpp"
#include "kneectl/closed_loop.hpp"
#include "config/scenario_config.hpp"

namespace kneectl {

// Receives every tick's record, in order.
using TickSink = std::function<void(const TickRecord<double>&)>;

// The scenario's fault path: `f(path)` with its FaultInjector when it has a
// faults: block, else with PerfectPath (the paper run). Returns f's result.
template <typename F>
decltype(auto) with_fault_path(const Scenario& scenario, F&& f) {
  if (!scenario.has_faults()) {
    PerfectPath<double> perfect;
    return f(perfect);
  }
  FaultInjector faults(scenario.faults);
  return f(faults);
}

struct RunOutcome {
  RunResult result{};              // completed, or how and at which tick it stopped
  std::string integrator_failure;  // the integrator's own words when it failed (CVODE), else empty
};
// "completed", "non_finite_state" or "integrator_failed" (the summaries' status).
[[nodiscard]] const char* status_name(RunStatus status) noexcept;

// Whether this build has the CVODE integrator.
[[nodiscard]] bool cvode_built() noexcept;

// The scenario's integrator, made before the run so that a CVODE setting it
// refuses is reported before any output. Throws CvodeError when CVODE
// refuses its settings, std::logic_error when the scenario names CVODE and
// cvode_built() is false. With CVODE, each run after the first resets it.
class ScenarioRunner {
 public:
  explicit ScenarioRunner(const Scenario& scenario);
  ScenarioRunner(const ScenarioRunner&) = delete;
  ScenarioRunner& operator=(const ScenarioRunner&) = delete;
  ~ScenarioRunner();

  // One run of the scenario, every record to `sink`. Never throws for a
  // failed run (the outcome says so).
  RunOutcome run(const TickSink& sink);
  // The same with `loop` in place of scenario.loop (knee_tune's changed gains).
  RunOutcome run(const ClosedLoopConfig<double>& loop, const TickSink& sink);

  // CVODE's work over the runs so far; empty with RK4.
  [[nodiscard]] std::optional<CvodeStats> cvode_stats() const;

 private:
  const Scenario& scenario_;
  std::unique_ptr<CvodeStepper> cvode_;
  bool ran_ = false;
};

// ScenarioRunner(scenario).run(sink).
RunOutcome run_scenario(const Scenario& scenario, const TickSink& sink);

}  // namespace kneectl
