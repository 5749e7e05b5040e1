// Sweeps, in scenarios per core-second (issue 23; docs/performance.md has the
// table). Items are scenarios, so items_per_second is scenarios per second of
// the process's CPU time (MeasureProcessCPUTime: the sweep's work runs on its
// worker thread, not the benchmark's).
//
// BM_SweepScenario/S: one knee_sweep scenario through run_sweep_scenario (load
//   the base with the draws, run, metrics, row), one at a time, rk4 with S
//   substeps (10: the paper's; 2: the old opt-in).
// BM_PaperBase/MODE: the paper scenario itself, loaded once, run 64 times:
//   0 rk4 × 10 (scalar ClosedLoop), 1 rk4-adaptive alone in its batch
//   (knee_sim's path), 2 rk4-adaptive in full batches (the sweep's).
// BM_Cohort300/MODE: knee_sweep --jobs 1 over 300 patients drawn from the
//   paper base (the cohort: T_f, c0, T_r drawn, two fatigue
//   thresholds), whole sweeps: 0 rk4 × 10 one at a time (main's default),
//   1 rk4-adaptive one at a time (--scalar), 2 rk4-adaptive batched (the
//   default). KNEECTL_SIMD=sse2 in the environment: the SSE2 kernel throughout.
// Counters: torque_evals (eqs 1–3 evaluations per scenario, the RHS's costly
//   part) for the adaptive runs of BM_PaperBase.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/batch_runner.hpp"
#include "sim/drawn_cohort.hpp"
#include "sim/sweep.hpp"

namespace {

const std::string kPaper = std::string(KNEECTL_SOURCE_DIR) + "/config/paper.yaml";

// The sweep of issue 13 (docs/sweep.md): three patient parameters drawn, a grid of two thresholds.
const std::string kSweep =
    kneectl::drawn_cohort_sweep(7, 150, 5, 10, "  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}\n");

void BM_SweepScenario(benchmark::State& state) {
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kSweep, "bench_sweep.yaml");
  std::vector<kneectl::Override> overrides{{"simulation.substeps", std::to_string(state.range(0))}};
  const kneectl::SweepBase base = kneectl::load_sweep_base(kPaper, overrides, spec);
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

class CountingJob final : public kneectl::BatchJob {
 public:
  CountingJob(const kneectl::Scenario& s, double& sum, double& evaluations) : s_(s), sum_(sum), evaluations_(evaluations) {}
  const kneectl::Scenario& scenario() const noexcept override { return s_; }
  void record(const kneectl::TickRecord<double>& r) override { sum_ += r.state[0]; }
  void finish(const kneectl::RunOutcome& /*outcome*/, double evaluations) override { evaluations_ += evaluations; }

 private:
  const kneectl::Scenario& s_;
  double& sum_;
  double& evaluations_;
};

constexpr int kPaperRuns = 64;

void BM_PaperBase(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  kneectl::Scenario s = kneectl::load_scenario(kPaper, {});
  if (mode != 0) s.integrator = kneectl::Integrator::rk4_adaptive;
  double sum = 0.0;
  double evaluations = 0.0;
  for (auto _ : state) {
    if (mode == 2) {
      int given = 0;
      kneectl::run_batched([&]() -> std::unique_ptr<kneectl::BatchJob> {
        if (given == kPaperRuns) return nullptr;
        ++given;
        return std::make_unique<CountingJob>(s, sum, evaluations);
      });
    } else {
      for (int i = 0; i < kPaperRuns; ++i) {
        double e = 0.0;
        if (mode == 1) {
          static_cast<void>(kneectl::run_batched_one(
              s, s.loop, [&sum](const kneectl::TickRecord<double>& r) { sum += r.state[0]; }, &e));
        } else {
          static_cast<void>(
              kneectl::run_scenario(s, [&sum](const kneectl::TickRecord<double>& r) { sum += r.state[0]; }));
          e = 40.0 * static_cast<double>(s.loop.duration_ticks);  // 10 substeps × 4 stages per tick
        }
        evaluations += e;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  const double scenarios = static_cast<double>(state.iterations()) * kPaperRuns;
  state.SetItemsProcessed(static_cast<std::int64_t>(scenarios));
  state.counters["torque_evals"] = evaluations / scenarios;
  state.SetLabel(mode == 0 ? "rk4x10 scalar" : mode == 1 ? "rk4-adaptive, one lane" : "rk4-adaptive, batched");
}
BENCHMARK(BM_PaperBase)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_Cohort300(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kSweep, "bench_sweep.yaml");
  const kneectl::SweepBase base =
      kneectl::load_sweep_base(kPaper, kneectl::with_sweep_integrator(mode == 0 ? "base" : "rk4-adaptive", {}), spec);
  kneectl::SweepOptions options;
  options.jobs = 1;
  options.batched = mode >= 2;
  std::uint64_t failed = 0;
  for (auto _ : state) {
    failed += kneectl::run_sweep(base, spec, options, [](const std::string& row) { benchmark::DoNotOptimize(row.data()); });
  }
  if (failed != 0) state.SkipWithError("a scenario failed");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(spec.scenario_count()));
  state.SetLabel(mode == 0 ? "rk4x10, one at a time" : mode == 1 ? "rk4-adaptive, one at a time"
                                                                  : "rk4-adaptive, batched");
}
BENCHMARK(BM_Cohort300)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
