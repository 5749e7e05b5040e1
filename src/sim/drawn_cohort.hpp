// The drawn cohorts the batched simulator's test and benchmark share
// (tests/cli/batch_sim_test.cpp, bench/bench_sweep.cpp; issue 23): patients
// drawn from the paper base, T_f normal, c0 uniform, T_r lognormal (the
// sweep of docs/sweep.md), plus what each adds. One definition, so the two
// cannot drift apart in what "a drawn patient" is.
#pragma once

#include <cstdint>
#include <string>

namespace kneectl {

// A sweep file's text: `samples` patients drawn with `seed`, T_f's standard
// deviation `fatigue_sd_s` (truncated to [min_fatigue_s, 60] s), and
// `extra_parameters` (more "  key: {...}\n" lines) after the three draws.
[[nodiscard]] inline std::string drawn_cohort_sweep(std::uint64_t seed, std::uint64_t samples, double fatigue_sd_s,
                                                    double min_fatigue_s, const std::string& extra_parameters) {
  const auto num = [](double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
    return s;
  };
  return "seed: " + std::to_string(seed) + "\nsamples: " + std::to_string(samples) +
         "\nparameters:\n"
         "  plant.muscle.fatigue_tau_s: {normal: {mean: 29.17, sd: " + num(fatigue_sd_s) + "}, min: " +
         num(min_fatigue_s) + ", max: 60}\n"
         "  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n"
         "  plant.muscle.recovery_tau_s: {lognormal: {median: 48, sigma: 0.3}}\n" + extra_parameters;
}

}  // namespace kneectl
