// The paper scenario with the CVODE reference integrator (spec §6: BDF, dense
// solver, re-initialised at every tick, rtol 1e-10, atol 1e-12), for
// comparison with RK4 in the same table. Items are ticks.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "bench_support.hpp"
#include "sim/cvode_stepper.hpp"

namespace {

void BM_ScenarioCvode(benchmark::State& state) {
  const auto duration_ticks = static_cast<std::uint64_t>(state.range(0)) * 100;
  kneectl::ClosedLoop<double> loop(kneectl::bench::paper_config<double>(duration_ticks));
  kneectl::CvodeStepper stepper;  // spec defaults: rtol 1e-10, atol 1e-12
  kneectl::CvodeStats last{};
  for (auto _ : state) {
    stepper.reset();
    kneectl::bench::FoldSink<double> sink{};
    const kneectl::RunResult result = loop.run(stepper, sink);
    benchmark::DoNotOptimize(result);
    benchmark::DoNotOptimize(sink);
    if (result.status != kneectl::RunStatus::completed) state.SkipWithError("run did not complete");
    last = stepper.stats();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(duration_ticks + 1));
  // Solver work of one run (identical every run: the simulation is deterministic).
  state.counters["rhs_evals"] = static_cast<double>(last.rhs_evals);
  state.counters["bdf_steps"] = static_cast<double>(last.steps);
  state.counters["jac_evals"] = static_cast<double>(last.jac_evals);
}
BENCHMARK(BM_ScenarioCvode)->ArgName("duration_s")->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScenarioCvode)->Name("Scaling/ScenarioCvode")->ArgName("duration_s")->Arg(10)->Arg(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
