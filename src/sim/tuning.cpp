#include "sim/tuning.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <new>
#include <optional>
#include <utility>
#include <vector>

#include "kneectl/closed_loop.hpp"
#include "sim/run_scenario.hpp"

namespace kneectl {

namespace {

// Each cost once: its --cost word, its unit and the summary figure it reads.
struct CostRow {
  TuneCost cost;
  const char* name;
  const char* unit;
  double RunSummary::*figure;
};
constexpr CostRow kCosts[] = {
    {TuneCost::ise, "ise", "rad^2 s", &RunSummary::ise_rad2_s},
    {TuneCost::iae, "iae", "rad s", &RunSummary::iae_rad_s},
    {TuneCost::itae, "itae", "rad s^2", &RunSummary::itae_rad_s2},
};

const CostRow& row_of(TuneCost cost) noexcept {
  for (const CostRow& r : kCosts)
    if (r.cost == cost) return r;
  return kCosts[0];
}

}  // namespace

const char* to_string(TuneLoop loop) noexcept { return loop == TuneLoop::motor ? "motor" : "fes"; }
const char* to_string(TuneCost cost) noexcept { return row_of(cost).name; }
const char* cost_unit(TuneCost cost) noexcept { return row_of(cost).unit; }

std::optional<TuneLoop> tune_loop_named(std::string_view name) noexcept {
  for (const TuneLoop loop : {TuneLoop::motor, TuneLoop::fes})
    if (name == to_string(loop)) return loop;
  return std::nullopt;
}

std::optional<TuneCost> tune_cost_named(std::string_view name) noexcept {
  for (const CostRow& r : kCosts)
    if (name == r.name) return r.cost;
  return std::nullopt;
}

const char* scheduler_for(TuneLoop loop) noexcept { return loop == TuneLoop::motor ? "motor_only" : "fes_only"; }

namespace {

PidConfig<double>& pid_of(ControllerConfig<double>& c, TuneLoop loop) noexcept {
  return loop == TuneLoop::motor ? c.motor_pid : c.fes_pid;
}

double figure(const RunSummary& s, TuneCost cost) noexcept { return s.*row_of(cost).figure; }

// kFailureCost · (2 − done), done = the share of the run before the failure.
double failure_cost(std::uint64_t failed_tick, std::uint64_t duration_ticks) noexcept {
  const double done = duration_ticks == 0 ? 0.0
                                          : std::clamp(static_cast<double>(failed_tick) /
                                                           static_cast<double>(duration_ticks),
                                                       0.0, 1.0);
  return kFailureCost * (2.0 - done);
}

}  // namespace

PidGains<double> gains_of(const Scenario& scenario, TuneLoop loop) noexcept {
  return loop == TuneLoop::motor ? scenario.loop.controller.motor_pid.gains : scenario.loop.controller.fes_pid.gains;
}

Evaluation evaluate_gains(const Scenario& scenario, TuneLoop loop, const PidGains<double>& gains, TuneCost cost,
                          const TuneWindow& window) {
  Evaluation ev{};
  // Every run is scored with RK4 (knee_tune warns about another integrator).
  Scenario run = scenario;
  run.integrator = Integrator::rk4;
  const ClosedLoopConfig<double>& config = run.loop;
  pid_of(run.loop.controller, loop).gains = gains;
  if (!(gains.kp >= 0.0 && gains.ki >= 0.0 && gains.kd >= 0.0)) {
    ev.failure = "a gain is negative or NaN";
    return ev;
  }
  if (const ParamError e = config.controller.validate(); !e.ok()) {
    ev.failure = std::string("the controller rejects the gains: ") + e.field + ": " + e.expected;
    return ev;
  }

  MetricsOptions metrics_options{};
  metrics_options.ramp_end_s = scenario.reference_settled_s();
  metrics_options.error_window_start_s = window.start_s;
  metrics_options.error_window_end_s = window.end_s;
  RunMetrics metrics(metrics_options);
  std::optional<std::uint64_t> fault_tick;
  FaultCause fault = FaultCause::none;
  const RunResult result = run_scenario(run, [&](const TickRecord<double>& record) {
    metrics.add(record);
    if (!fault_tick && record.command.fault != FaultCause::none) {
      fault_tick = record.tick;
      fault = record.command.fault;
    }
  }).result;
  ev.summary = metrics.summary();

  if (result.status != RunStatus::completed) {
    ev.cost = failure_cost(result.failed_tick, config.duration_ticks);
    ev.failure = "the run failed at tick " + std::to_string(result.failed_tick) +
                 (result.status == RunStatus::non_finite_state ? " (non-finite state)" : " (integrator failed)");
    return ev;
  }
  if (fault_tick) {
    ev.cost = failure_cost(*fault_tick, config.duration_ticks);
    ev.failure = "safety fault " + std::to_string(static_cast<int>(fault)) + " latched at tick " +
                 std::to_string(*fault_tick);
    return ev;
  }
  const double c = figure(ev.summary, cost);
  if (!std::isfinite(c)) {
    ev.cost = kFailureCost * 2.0;
    ev.failure = "the cost is not finite";
    return ev;
  }
  ev.cost = c;
  ev.ok = true;
  return ev;
}

namespace {

// Why NLopt stopped, in the report's words (any other result: "stopped").
constexpr std::pair<nlopt::result, const char*> kStopReasons[] = {
    {nlopt::SUCCESS, "converged"},
    {nlopt::STOPVAL_REACHED, "stop value reached"},
    {nlopt::FTOL_REACHED, "cost tolerance reached"},
    {nlopt::XTOL_REACHED, "gain tolerance reached"},
    {nlopt::MAXEVAL_REACHED, "evaluation cap reached"},
    {nlopt::MAXTIME_REACHED, "time cap reached"},
};

const char* describe(nlopt::result r) noexcept {
  for (const auto& [result, text] : kStopReasons)
    if (result == r) return text;
  return "stopped";
}

struct Search {
  const Scenario* scenario = nullptr;
  const TuneOptions* options = nullptr;
  const std::function<void(const TuneProgress&)>* progress = nullptr;
  std::array<double, 3> scale{};
  TuneResult* result = nullptr;

  PidGains<double> gains_at(const double* y) const noexcept {
    // The bounds keep y >= 0; the max() also maps a stray −0 to 0.
    return {std::max(0.0, y[0]) * scale[0], std::max(0.0, y[1]) * scale[1], std::max(0.0, y[2]) * scale[2]};
  }

  double evaluate(const PidGains<double>& g) {
    Evaluation ev = evaluate_gains(*scenario, options->loop, g, options->cost, options->window);
    ++result->evaluations;
    // Strictly better only, so ties keep the earlier (the start's) gains.
    const bool improved = ev.cost < result->after.cost;
    if (improved) {
      result->best = g;
      result->after = ev;
    }
    if (*progress)
      (*progress)({result->evaluations, g, ev.cost, result->after.cost, improved});
    return ev.cost;
  }

  static double objective(unsigned n, const double* y, double* grad, void* data) {
    static_cast<void>(n);
    static_cast<void>(grad);  // derivative-free: NLopt never asks
    Search& s = *static_cast<Search*>(data);
    try {
      return s.evaluate(s.gains_at(y));
    } catch (const std::bad_alloc&) {
      throw;
    } catch (...) {
      return kFailureCost * 2.0;
    }
  }
};

}  // namespace

TuneResult tune_loop(const Scenario& scenario, const TuneOptions& options,
                     const std::function<void(const TuneProgress&)>& progress) {
  TuneResult result{};
  result.start = gains_of(scenario, options.loop);
  Search search{&scenario, &options, &progress, {}, &result};
  const std::array<double, 3> start{result.start.kp, result.start.ki, result.start.kd};
  std::vector<double> y0(3), lower(3, 0.0), upper(3, options.upper_factor);
  for (std::size_t i = 0; i < 3; ++i) {
    // Searched as y = gain / scale in [0, upper_factor], so the three gains,
    // whatever their units, move on one scale (BOBYQA's trust region is round).
    const bool positive = std::isfinite(start[i]) && start[i] > 0.0;
    search.scale[i] = positive ? start[i] : 1.0;
    y0[i] = positive ? 1.0 : 0.0;
  }

  // The start, explicitly: the result is compared with it.
  result.before = evaluate_gains(scenario, options.loop, result.start, options.cost, options.window);
  result.best = result.start;
  result.after = result.before;
  result.evaluations = 1;
  if (progress) progress({1, result.start, result.before.cost, result.before.cost, true});
  if (options.max_evaluations == 0) {
    result.stop_reason = "no search (evaluation cap 0)";
    return result;
  }

  try {
    nlopt::opt opt(nlopt::LN_BOBYQA, 3);
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_min_objective(&Search::objective, &search);
    opt.set_maxeval(static_cast<int>(std::min<std::uint32_t>(options.max_evaluations, 1u << 30)));
    opt.set_xtol_rel(1e-4);
    opt.set_ftol_rel(1e-9);
    // A first trust region of ±0.25 of each start gain (within the bounds).
    opt.set_initial_step(std::vector<double>(3, std::min(0.25, options.upper_factor / 4.0)));
    std::vector<double> y = y0;
    double f = 0.0;
    result.stop_reason = describe(opt.optimize(y, f));
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "round-off limited (best kept)";
  } catch (const std::exception& e) {
    result.stop_reason = std::string("search stopped: ") + e.what() + " (best kept)";
  }
  // Never worse than the start (evaluate() keeps only strict improvements,
  // and the start was the first evaluation).
  if (!(result.after.cost < result.before.cost)) {
    result.best = result.start;
    result.after = result.before;
  }
  return result;
}

}  // namespace kneectl
