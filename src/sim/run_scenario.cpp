#include "sim/run_scenario.hpp"

#include "sim/batch_runner.hpp"

namespace kneectl {

const char* status_name(RunStatus status) noexcept {
  if (status == RunStatus::non_finite_state) return "non_finite_state";
  if (status == RunStatus::integrator_failed) return "integrator_failed";
  return "completed";
}

bool cvode_built() noexcept {
#if defined(KNEECTL_HAVE_CVODE)
  return true;
#else
  return false;
#endif
}

ScenarioRunner::ScenarioRunner(const Scenario& scenario) : scenario_(scenario) {
  if (scenario.integrator != Integrator::cvode) return;
#if defined(KNEECTL_HAVE_CVODE)
  const std::optional<long> max_steps =
      scenario.cvode_max_steps ? std::optional<long>(static_cast<long>(*scenario.cvode_max_steps)) : std::nullopt;
  cvode_ = std::make_unique<CvodeStepper>(scenario.cvode_rtol, scenario.cvode_atol, max_steps);
#else
  throw std::logic_error("the cvode integrator is not built in");
#endif
}

ScenarioRunner::~ScenarioRunner() = default;

RunOutcome ScenarioRunner::run(const TickSink& sink) { return run(scenario_.loop, sink); }

RunOutcome ScenarioRunner::run(const ClosedLoopConfig<double>& config, const TickSink& sink) {
  ClosedLoop<double> loop(config);
  RunOutcome out;
#if defined(KNEECTL_HAVE_CVODE)
  if (cvode_) {
    if (ran_) cvode_->reset();
    ran_ = true;
    out.result = with_fault_path(scenario_, [&](auto& path) { return loop.run(*cvode_, sink, path); });
    if (out.result.status == RunStatus::integrator_failed) out.integrator_failure = cvode_->error_message();
    return out;
  }
#endif
  ran_ = true;
  // rk4-adaptive runs through the batched simulator, alone in its batch: the
  // same bits as the scenario's row in any sweep.
  if (scenario_.integrator == Integrator::rk4_adaptive) return run_batched_one(scenario_, config, sink);
  Rk4Stepper<double> rk4{config.substeps};
  out.result = with_fault_path(scenario_, [&](auto& path) { return loop.run(rk4, sink, path); });
  return out;
}

std::optional<CvodeStats> ScenarioRunner::cvode_stats() const {
#if defined(KNEECTL_HAVE_CVODE)
  if (cvode_) return cvode_->stats();
#endif
  return std::nullopt;
}

RunOutcome run_scenario(const Scenario& scenario, const TickSink& sink) {
  ScenarioRunner runner(scenario);
  return runner.run(sink);
}

}  // namespace kneectl
