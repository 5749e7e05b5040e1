// Issue 21's synthetic "true" patient (docs/identification.md section 6): the
// hidden patient whose identification trial the fit targets are measured on,
// shared by tests/cli/knee_fit_test.cpp and bench/bench_fit.cpp so that the
// benchmark times the fit the tests check. It differs from the paper's by
// 5-60 % on each of the 11 keys (strength 0.8 as c0-c2 x 0.8), and
// the controller keeps the paper's eq 4 (what a lab believes before the fit).
// scripts/identification_demo.py carries the same values (TRUTH).
#pragma once

#include <string>
#include <vector>

#include "config/config_loader.hpp"

namespace kneectl::fit_synthetic {

// The 11 keys, in knee_fit's --fit order.
inline const std::vector<std::string> kElevenKeys = {
    "plant.passive.phi0_rad",        "plant.passive.d1",
    "plant.passive.d2",              "plant.muscle.activation_tau_s",
    "plant.stimulator.threshold_current_mA", "plant.stimulator.saturation_current_mA",
    "plant.muscle.fatigue_tau_s",    "plant.muscle.recovery_tau_s",
    "plant.shank.mass_kg",           "plant.muscle.c3",
    "plant.muscle.strength"};

struct Truth {
  const char* key;
  double value;
};

inline const std::vector<Truth> kTruth = {
    {"plant.passive.phi0_rad", 1.32},         {"plant.passive.d1", 2.6},
    {"plant.passive.d2", 3.0},                {"plant.muscle.activation_tau_s", 0.2},
    {"plant.stimulator.threshold_current_mA", 19.5}, {"plant.stimulator.saturation_current_mA", 52},
    {"plant.muscle.fatigue_tau_s", 22},       {"plant.muscle.recovery_tau_s", 65},
    {"plant.shank.mass_kg", 4.5},             {"plant.muscle.c3", 0.15},
    {"plant.muscle.strength", 0.8}};

// The config overrides that make `truth` the plant (strength as the paper's
// c0-c2 scaled), with the controller's eq 4 at the paper's values.
inline std::vector<Override> truth_overrides(const std::vector<Truth>& truth = kTruth) {
  std::vector<Override> o;
  for (const Truth& t : truth) {
    if (std::string(t.key) == "plant.muscle.strength") {
      o.push_back({"plant.muscle.c0", std::to_string(95.95 * t.value)});
      o.push_back({"plant.muscle.c1", std::to_string(278.11 * t.value)});
      o.push_back({"plant.muscle.c2", std::to_string(-139.05 * t.value)});
    } else {
      o.push_back({t.key, std::to_string(t.value)});
    }
  }
  o.push_back({"controller.model.stimulator.threshold_current_mA", "18.1"});
  o.push_back({"controller.model.stimulator.saturation_current_mA", "60"});
  return o;
}

}  // namespace kneectl::fit_synthetic
