// knee_fit's unit of work (issue 21, docs/identification.md "Speed"): the
// issue's 11-key fit of one synthetic identification trial, in process, on
// one thread: config/identification.yaml run on the hidden patient of the
// tests (src/sim/fit_synthetic_patient.hpp), 0.3 deg Gaussian noise on theta_deg, fitted
// from the paper's values. The trial is made once, outside the timing.
//   BM_FitElevenKeys:  the target (<= 20 s, stretch <= 2 s)
//   BM_FitTwoKeys:     d2 and T_a of a 20 s trial (what the smoke test runs)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "kneectl/closed_loop.hpp"
#include "sim/csv_writer.hpp"
#include "sim/fit.hpp"
#include "sim/fit_synthetic_patient.hpp"

namespace {

const std::string kIdentification = std::string(KNEECTL_SOURCE_DIR) + "/config/identification.yaml";

using kneectl::fit_synthetic::kElevenKeys;

// knee_sim's CSV of the identification protocol on `overrides`, theta_deg + N(0, 0.3²) (seed 1).
std::string make_trial(const std::string& name, const std::vector<kneectl::Override>& overrides) {
  const kneectl::Scenario s = kneectl::load_scenario(kIdentification, overrides);
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return {};
  {
    kneectl::CsvWriter csv(f);
    csv.write_header();
    kneectl::ClosedLoop<double> loop(s.loop);
    loop.run([&](const kneectl::TickRecord<double>& r) {
      kneectl::CsvRow row = kneectl::make_csv_row(r);
      row.theta_deg += noise(rng);
      csv.write_row(row);
    });
  }
  std::fclose(f);
  return path;
}

void run_fit(benchmark::State& state, const std::string& trial, const std::vector<std::string>& keys) {
  if (trial.empty()) {
    state.SkipWithError("cannot write the trial");
    return;
  }
  const kneectl::FitRequest request{kIdentification, {trial}, keys, {}};
  int evaluations = 0;
  bool converged = true;
  for (auto _ : state) {
    const kneectl::FitReport report = kneectl::fit(request);
    evaluations = report.evaluations;
    converged = converged && report.converged;
    benchmark::DoNotOptimize(report.parameters.data());
  }
  if (!converged) state.SkipWithError("the fit did not converge");
  state.counters["evaluations"] = evaluations;
}

void BM_FitElevenKeys(benchmark::State& state) {
  static const std::string trial = make_trial("kneectl_bench_fit_11.csv", kneectl::fit_synthetic::truth_overrides());
  run_fit(state, trial, kElevenKeys);
}
BENCHMARK(BM_FitElevenKeys)->Unit(benchmark::kSecond)->Iterations(3);

void BM_FitTwoKeys(benchmark::State& state) {
  static const std::string trial =
      make_trial("kneectl_bench_fit_2.csv", {{"simulation.duration_s", "20"}, {"plant.passive.d2", "3.5"},
                                             {"plant.muscle.activation_tau_s", "0.3"}});
  run_fit(state, trial, {"plant.passive.d2", "plant.muscle.activation_tau_s"});
}
BENCHMARK(BM_FitTwoKeys)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
