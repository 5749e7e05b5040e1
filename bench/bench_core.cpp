// Core benchmarks (issue 7): the controller tick in double and float, the
// fatigue observer alone (its share of the tick), the plant right-hand side,
// one RK4 tick of the plant, the 400,000 bare right-hand-side evaluations the
// paper scenario needs, and the paper scenario itself (RK4), also over
// durations 10/100/1000 s and substeps 1/2/4/10.
//
// Items are ticks (or evaluations), so items_per_second is ticks/s. Every
// result goes through benchmark::DoNotOptimize; inputs that would otherwise
// be loop invariant are passed through it too, so the compiler must assume
// they changed and cannot hoist the work out of the loop.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <memory>

#include "bench_support.hpp"
#include "kneectl/core.hpp"

namespace {

using kneectl::bench::kPaperRecords;
using kneectl::bench::kPaperTicks;

template <typename Scalar>
const kneectl::bench::PaperTrajectory<Scalar>& trajectory() {
  static const auto traj = [] {
    auto t = std::make_unique<kneectl::bench::PaperTrajectory<Scalar>>();
    kneectl::bench::record_paper_trajectory(*t);
    return t;
  }();
  return *traj;
}

// Ticks `controller` once an iteration on input(k), the k-th record of the
// paper run, restarting it (power-on reset) where the run ends: 1 tick in
// 10,001. The input and the command pass through DoNotOptimize.
template <typename Scalar, typename Input>
void tick_along(benchmark::State& state, kneectl::HybridController<Scalar>& controller, Input input) {
  std::size_t k = 0;
  for (auto _ : state) {
    auto sample = input(k);
    benchmark::DoNotOptimize(sample);
    const kneectl::Command<Scalar> cmd = controller.tick(sample);
    benchmark::DoNotOptimize(cmd);
    if (++k == kPaperRecords) {
      k = 0;
      controller.power_on_reset();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// One controller tick on the θ the closed loop measures, cycling through the
// paper run (the controller is reset where the run restarts, 1 in 10,001).
template <typename Scalar>
void BM_ControllerTick(benchmark::State& state) {
  const auto& traj = trajectory<Scalar>();
  kneectl::HybridController<Scalar> controller(kneectl::bench::paper_config<Scalar>().controller);
  tick_along(state, controller, [&](std::size_t k) { return traj.theta[k]; });
}
BENCHMARK_TEMPLATE(BM_ControllerTick, double);
BENCHMARK_TEMPLATE(BM_ControllerTick, float);

// The same tick with the fatigue estimator (issue 15) in place of the
// observer: one EKF correction and one prediction (RK4 over the 5-state
// model, 10 substeps, and F P Fᵀ) per tick.
template <typename Scalar>
void BM_ControllerTickEstimator(benchmark::State& state) {
  const auto& traj = trajectory<Scalar>();
  kneectl::ControllerConfig<Scalar> config = kneectl::bench::paper_config<Scalar>().controller;
  config.estimator.enabled = true;
  kneectl::HybridController<Scalar> controller(config);
  tick_along(state, controller, [&](std::size_t k) { return traj.theta[k]; });
}
BENCHMARK_TEMPLATE(BM_ControllerTickEstimator, double);
BENCHMARK_TEMPLATE(BM_ControllerTickEstimator, float);

// The same tick with every protection on, fed a full sensor sample (counter
// checked), as firmware would call it.
template <typename Scalar>
void BM_ControllerTickProtected(benchmark::State& state) {
  static kneectl::bench::PaperTrajectory<Scalar> traj;
  kneectl::bench::record_paper_trajectory(traj);
  kneectl::HybridController<Scalar> controller(kneectl::bench::protected_controller<Scalar>());
  tick_along(state, controller, [&](std::size_t k) {
    kneectl::SensorSample<Scalar> sample{};
    sample.theta_rad = traj.theta[k];
    sample.sequence = static_cast<std::uint32_t>(k);
    sample.has_sequence = true;
    return sample;
  });
}
BENCHMARK_TEMPLATE(BM_ControllerTickProtected, double);
BENCHMARK_TEMPLATE(BM_ControllerTickProtected, float);

// What the observer's substeps cost: the tick with 1, 2, 4 and 10 observer
// substeps (spec §4 step 6 fixes 10 for the paper: the plant's substeps).
void BM_ControllerTickObserverSubsteps(benchmark::State& state) {
  const auto& traj = trajectory<double>();
  auto config = kneectl::bench::paper_config<double>().controller;
  config.observer_substeps = static_cast<std::uint32_t>(state.range(0));
  kneectl::HybridController<double> controller(config);
  tick_along(state, controller, [&](std::size_t k) { return traj.theta[k]; });
}
BENCHMARK(BM_ControllerTickObserverSubsteps)->ArgName("observer_substeps")->Arg(1)->Arg(2)->Arg(4)->Arg(10);

// The observer's part of the tick: 10 RK4 substeps of the 2-state muscle model.
template <typename Scalar>
void BM_ObserverAdvance(benchmark::State& state) {
  const auto& traj = trajectory<Scalar>();
  const auto config = kneectl::bench::paper_config<Scalar>().controller;
  const kneectl::FatigueObserver<Scalar> observer(config.observer, Scalar(1) / config.rate_hz,
                                                  config.observer_substeps);
  kneectl::FatigueObserverState<Scalar> s{};
  std::size_t k = 0;
  for (auto _ : state) {
    Scalar u = traj.input[k].u_fes;
    benchmark::DoNotOptimize(u);
    observer.advance(s, u);
    benchmark::DoNotOptimize(s);
    if (++k == kPaperRecords) {
      k = 0;
      s = {};
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK_TEMPLATE(BM_ObserverAdvance, double);
BENCHMARK_TEMPLATE(BM_ObserverAdvance, float);

// One evaluation of the plant's dx/dt at the states of the paper run.
template <typename Scalar>
void BM_PlantDerivative(benchmark::State& state) {
  const auto& traj = trajectory<Scalar>();
  const kneectl::KneePlant<Scalar> plant(kneectl::bench::paper_config<Scalar>().plant);
  std::size_t k = 0;
  for (auto _ : state) {
    kneectl::PlantState<Scalar> x = traj.state[k];
    benchmark::DoNotOptimize(x);
    const kneectl::PlantState<Scalar> dx = plant.derivative(x, traj.input[k]);
    benchmark::DoNotOptimize(dx);
    if (++k == kPaperRecords) k = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK_TEMPLATE(BM_PlantDerivative, double);
BENCHMARK_TEMPLATE(BM_PlantDerivative, float);

// The right-hand-side work of the paper scenario alone: 10,000 ticks ×
// 10 substeps × 4 stages = 400,000 evaluations, at each tick's state.
void BM_PaperRhsEvaluations(benchmark::State& state) {
  const auto& traj = trajectory<double>();
  const kneectl::KneePlant<double> plant(kneectl::bench::paper_config<double>().plant);
  constexpr int kEvalsPerTick = 10 * 4;
  for (auto _ : state) {
    for (std::size_t k = 0; k < kPaperTicks; ++k) {
      for (int j = 0; j < kEvalsPerTick; ++j) {
        kneectl::PlantState<double> x = traj.state[k];
        benchmark::DoNotOptimize(x);
        const kneectl::PlantState<double> dx = plant.derivative(x, traj.input[k]);
        benchmark::DoNotOptimize(dx);
      }
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(kPaperTicks * kEvalsPerTick));
}
BENCHMARK(BM_PaperRhsEvaluations)->Unit(benchmark::kMillisecond);

// One plant tick: RK4 with 10 substeps over 10 ms, commands held.
template <typename Scalar>
void BM_Rk4Tick(benchmark::State& state) {
  const auto& traj = trajectory<Scalar>();
  const kneectl::KneePlant<Scalar> plant(kneectl::bench::paper_config<Scalar>().plant);
  const kneectl::Rk4Stepper<Scalar> stepper{kneectl::bench::kPaperSubsteps};
  const Scalar dt_s = Scalar(0.01);
  std::size_t k = 0;
  for (auto _ : state) {
    kneectl::PlantState<Scalar> x = traj.state[k];
    benchmark::DoNotOptimize(x);
    stepper.advance(plant, x, traj.input[k], dt_s);
    benchmark::DoNotOptimize(x);
    if (++k == kPaperTicks) k = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK_TEMPLATE(BM_Rk4Tick, double);
BENCHMARK_TEMPLATE(BM_Rk4Tick, float);

// The closed loop in process: controller + RK4 plant + a folding sink.
// Args: duration in s (at 100 Hz) and RK4 substeps (plant and observer).
template <typename Scalar>
void BM_ScenarioRk4(benchmark::State& state) {
  const auto duration_ticks = static_cast<std::uint64_t>(state.range(0)) * 100;
  const auto substeps = static_cast<std::uint32_t>(state.range(1));
  kneectl::ClosedLoop<Scalar> loop(kneectl::bench::paper_config<Scalar>(duration_ticks, substeps));
  for (auto _ : state) {
    kneectl::bench::FoldSink<Scalar> sink{};
    const kneectl::RunResult result = loop.run(sink);
    benchmark::DoNotOptimize(result);
    benchmark::DoNotOptimize(sink);
    if (result.status != kneectl::RunStatus::completed) state.SkipWithError("run did not complete");
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(duration_ticks + 1));
}
// The paper scenario: 100 s, 10 substeps.
BENCHMARK_TEMPLATE(BM_ScenarioRk4, double)->ArgNames({"duration_s", "substeps"})->Args({100, 10})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ScenarioRk4, float)->ArgNames({"duration_s", "substeps"})->Args({100, 10})
    ->Unit(benchmark::kMillisecond);
// Scaling: duration at 10 substeps, substeps at 100 s.
BENCHMARK_TEMPLATE(BM_ScenarioRk4, double)->Name("Scaling/ScenarioRk4<double>")
    ->ArgNames({"duration_s", "substeps"})
    ->Args({10, 10})->Args({1000, 10})
    ->Args({100, 1})->Args({100, 2})->Args({100, 4})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
