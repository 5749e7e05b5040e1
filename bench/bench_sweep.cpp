// knee_sweep's unit of work: one scenario of a sweep over config/paper.yaml
// run in process (load the base with the scenario's draws, run, metrics, the
// summary row), on one thread. Items are scenarios, so items_per_second is
// scenarios per core-second (docs/sweep.md has the figures).
//   /10: simulation.substeps 10, the paper's (bit-identical to knee_sim)
//   /2:  --set simulation.substeps=2 on the base (opt-in; θ within 3.1e-7 rad
//        of cvode on paper.yaml, tests/cvode checks <= 1e-6)
#include <benchmark/benchmark.h>

#include <cstdint>
#include <string>

#include "sim/sweep.hpp"

namespace {

// The sweep of issue 13 (docs/sweep.md): three patient parameters drawn, a grid of two thresholds.
constexpr const char* kSweep =
    "seed: 7\n"
    "samples: 200\n"
    "parameters:\n"
    "  plant.muscle.fatigue_tau_s: {normal: {mean: 29.17, sd: 5}, min: 10, max: 60}\n"
    "  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n"
    "  plant.muscle.recovery_tau_s: {lognormal: {median: 48, sigma: 0.3}}\n"
    "  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}\n";

void BM_SweepScenario(benchmark::State& state) {
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kSweep, "bench_sweep.yaml");
  std::vector<kneectl::Override> overrides{{"simulation.substeps", std::to_string(state.range(0))}};
  const kneectl::SweepBase base =
      kneectl::load_sweep_base(std::string(KNEECTL_SOURCE_DIR) + "/config/paper.yaml", overrides, spec);
  std::uint64_t index = 0;
  std::uint64_t failed = 0;
  for (auto _ : state) {
    const kneectl::ScenarioOutcome o = kneectl::run_sweep_scenario(base, spec, index);
    failed += o.ok ? 0 : 1;
    benchmark::DoNotOptimize(o.row.data());
    index = (index + 1) % spec.scenario_count();
  }
  if (failed != 0) state.SkipWithError("a scenario failed");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_SweepScenario)->Arg(10)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
