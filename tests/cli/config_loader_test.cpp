// The kneectl_sim loader called directly: what paper.yaml loads into, how
// errors are located, and the small helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "config_loader.hpp"

namespace {

namespace fs = std::filesystem;
const fs::path kConfigDir = fs::path(KNEECTL_SOURCE_DIR) / "config";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The core's defaults are the spec §8 reference run; paper.yaml must load
// into exactly them (the reference target differs by the deg→rad rounding).
TEST(ConfigLoader, PaperYamlLoadsTheCoreDefaults) {
  const kneectl::Scenario s = kneectl::load_scenario((kConfigDir / "paper.yaml").string());
  const kneectl::ClosedLoopConfig<double> d{};
  const auto& p = s.loop.plant;
  EXPECT_EQ(p.shank.mass_kg, d.plant.shank.mass_kg);
  EXPECT_EQ(p.shank.com_distance_m, d.plant.shank.com_distance_m);
  EXPECT_EQ(p.shank.inertia_kgm2, d.plant.shank.inertia_kgm2);
  EXPECT_EQ(p.shank.gravity_mps2, d.plant.shank.gravity_mps2);
  EXPECT_EQ(p.shank.theta_eq_rad, d.plant.shank.theta_eq_rad);
  EXPECT_EQ(p.passive.phi0_rad, d.plant.passive.phi0_rad);
  EXPECT_EQ(p.passive.d1, d.plant.passive.d1);
  EXPECT_EQ(p.passive.d2, d.plant.passive.d2);
  EXPECT_EQ(p.passive.d3, d.plant.passive.d3);
  EXPECT_EQ(p.passive.d4, d.plant.passive.d4);
  EXPECT_EQ(p.passive.d5, d.plant.passive.d5);
  EXPECT_EQ(p.passive.d6, d.plant.passive.d6);
  EXPECT_EQ(p.muscle.c0, d.plant.muscle.c0);
  EXPECT_EQ(p.muscle.c1, d.plant.muscle.c1);
  EXPECT_EQ(p.muscle.c2, d.plant.muscle.c2);
  EXPECT_EQ(p.muscle.c3, d.plant.muscle.c3);
  EXPECT_EQ(p.muscle.dynamics.activation_tau_s, d.plant.muscle.dynamics.activation_tau_s);
  EXPECT_EQ(p.muscle.dynamics.fatigue_tau_s, d.plant.muscle.dynamics.fatigue_tau_s);
  EXPECT_EQ(p.muscle.dynamics.recovery_tau_s, d.plant.muscle.dynamics.recovery_tau_s);
  EXPECT_EQ(p.muscle.dynamics.mu_min, d.plant.muscle.dynamics.mu_min);
  EXPECT_TRUE(s.loop.initial_state == d.initial_state);
  EXPECT_EQ(s.loop.duration_ticks, d.duration_ticks);
  EXPECT_EQ(s.loop.substeps, d.substeps);
  EXPECT_EQ(s.loop.fatigue_source, d.fatigue_source);
  const auto& c = s.loop.controller;
  EXPECT_EQ(c.rate_hz, d.controller.rate_hz);
  EXPECT_EQ(c.reference.type, d.controller.reference.type);
  EXPECT_NEAR(c.reference.target_rad, d.controller.reference.target_rad, 1e-15);  // 60° · π/180 vs π/3
  EXPECT_EQ(c.reference.ramp_s, d.controller.reference.ramp_s);
  EXPECT_EQ(c.motor_pid.gains.kp, d.controller.motor_pid.gains.kp);
  EXPECT_EQ(c.motor_pid.gains.ki, d.controller.motor_pid.gains.ki);
  EXPECT_EQ(c.motor_pid.gains.kd, d.controller.motor_pid.gains.kd);
  EXPECT_EQ(c.fes_pid.gains.kp, d.controller.fes_pid.gains.kp);
  EXPECT_EQ(c.fes_pid.gains.ki, d.controller.fes_pid.gains.ki);
  EXPECT_EQ(c.fes_pid.gains.kd, d.controller.fes_pid.gains.kd);
  EXPECT_EQ(c.fes_pid.output_min, 0.0);
  EXPECT_EQ(c.fes_pid.output_max, 1.0);
  EXPECT_EQ(c.scheduler.type, d.controller.scheduler.type);
  EXPECT_EQ(c.scheduler.dwell_ticks, d.controller.scheduler.dwell_ticks);
  EXPECT_EQ(c.scheduler.period_ticks, d.controller.scheduler.period_ticks);
  EXPECT_EQ(c.scheduler.fatigue_threshold, d.controller.scheduler.fatigue_threshold);
  EXPECT_EQ(c.transfer, d.controller.transfer);
  EXPECT_EQ(c.observer.activation_tau_s, d.controller.observer.activation_tau_s);
  EXPECT_EQ(c.observer.fatigue_tau_s, d.controller.observer.fatigue_tau_s);
  EXPECT_EQ(c.observer.recovery_tau_s, d.controller.observer.recovery_tau_s);
  EXPECT_EQ(c.observer.mu_min, d.controller.observer.mu_min);
  EXPECT_EQ(c.observer_substeps, d.controller.observer_substeps);
  EXPECT_EQ(c.stimulator.threshold_current_mA, d.controller.stimulator.threshold_current_mA);
  EXPECT_EQ(c.stimulator.saturation_current_mA, d.controller.stimulator.saturation_current_mA);
  EXPECT_EQ(s.integrator, kneectl::Integrator::rk4);
  EXPECT_EQ(s.cvode_rtol, 1e-10);
  EXPECT_EQ(s.cvode_atol, 1e-12);
  EXPECT_EQ(s.reference_settled_s(), 5.0);
  EXPECT_TRUE(c.validate().ok());
}

TEST(ConfigLoader, ErrorCarriesFileLineAndKeyPath) {
  std::string text = read_text(kConfigDir / "paper.yaml");
  const std::string needle = "    kp: 1.87";
  const std::size_t at = text.find(needle);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, needle.size(), "    kp: abc");
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  try {
    static_cast<void>(kneectl::load_scenario_text(text, "paper.yaml"));
    FAIL() << "no error";
  } catch (const kneectl::ConfigError& e) {
    EXPECT_EQ(e.file(), "paper.yaml");
    EXPECT_EQ(e.key_path(), "controller.fes_pid.kp");
    EXPECT_EQ(e.line(), line);
    EXPECT_EQ(std::string(e.what()),
              "paper.yaml:" + std::to_string(line) + ": controller.fes_pid.kp: expected a finite number, got \"abc\"");
  }
}

TEST(ConfigLoader, OverridesPassTheSameChecks) {
  const std::string path = (kConfigDir / "paper.yaml").string();
  const kneectl::Scenario s =
      kneectl::load_scenario(path, {{"controller.scheduler.dwell_s", "5"}, {"simulation.integrator", "cvode"},
                                    {"controller.fatigue_observer.mu_min", "0.5"}});
  EXPECT_EQ(s.loop.controller.scheduler.dwell_ticks, 500u);
  EXPECT_EQ(s.integrator, kneectl::Integrator::cvode);
  EXPECT_EQ(s.loop.controller.observer.mu_min, 0.5);
  EXPECT_EQ(s.loop.plant.muscle.dynamics.mu_min, 2.61e-9);  // the plant keeps its own
  EXPECT_THROW(static_cast<void>(kneectl::load_scenario(path, {{"controller.scheduler.dwell_s", "5.001"}})),
               kneectl::ConfigError);
  EXPECT_THROW(static_cast<void>(kneectl::load_scenario(path, {{"plant.shank.mass", "5"}})), kneectl::ConfigError);
}

TEST(ConfigLoader, SchedulerKeysOptionalOutsidePdt) {
  std::string text = "plant:\n";
  // paper.yaml without the scheduler's dwell/period/threshold, as fes_only
  std::string paper = read_text(kConfigDir / "fes_only.yaml");
  for (const char* key : {"    dwell_s:", "    period_s:", "    fatigue_threshold:"}) {
    const std::size_t at = paper.find(key);
    ASSERT_NE(at, std::string::npos);
    paper.erase(at, paper.find('\n', at) - at + 1);
  }
  const kneectl::Scenario s = kneectl::load_scenario_text(paper, "fes_only_trimmed.yaml");
  EXPECT_EQ(s.loop.controller.scheduler.type, kneectl::SchedulerType::fes_only);
  // ... but required under pdt
  EXPECT_THROW(static_cast<void>(kneectl::load_scenario_text(paper, "x.yaml", {{"controller.scheduler.type", "pdt"}})),
               kneectl::ConfigError);
}

TEST(ConfigLoader, EveryKeyPathIsAcceptedByOverride) {
  const std::string path = (kConfigDir / "paper.yaml").string();
  for (const std::string_view key : kneectl::config_key_paths()) {
    // Each key can be named; a wrong value must then fail on the value, not the key.
    try {
      static_cast<void>(kneectl::load_scenario(path, {{std::string(key), "not-a-value"}}));
      ADD_FAILURE() << key << " accepted a junk value";
    } catch (const kneectl::ConfigError& e) {
      EXPECT_EQ(e.key_path(), key);
      EXPECT_EQ(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
    }
  }
}

TEST(ConfigLoader, SineReferenceIsConvertedToRadians) {
  const kneectl::Scenario s = kneectl::load_scenario((kConfigDir / "sine_tracking.yaml").string());
  EXPECT_EQ(s.loop.controller.reference.type, kneectl::ReferenceType::sine);
  EXPECT_NEAR(s.loop.controller.reference.amplitude_rad, 20.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_EQ(s.reference_settled_s(), 0.0);
}

TEST(ConfigLoader, FileSizeLimitIsChecked) {
  kneectl::LoaderLimits small;
  small.max_file_bytes = 100;
  EXPECT_THROW(static_cast<void>(kneectl::load_scenario((kConfigDir / "paper.yaml").string(), {}, small)),
               kneectl::ConfigError);
}

TEST(ParseOverride, SplitsAtTheFirstEquals) {
  const auto o = kneectl::parse_override("controller.reference.type=sine=x");
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->key_path, "controller.reference.type");
  EXPECT_EQ(o->value, "sine=x");
  const auto empty_value = kneectl::parse_override("a.b=");
  ASSERT_TRUE(empty_value.has_value());
  EXPECT_EQ(empty_value->value, "");
  EXPECT_FALSE(kneectl::parse_override("no_equals").has_value());
  EXPECT_FALSE(kneectl::parse_override("=1").has_value());
  EXPECT_FALSE(kneectl::parse_override("a..b=1").has_value());
  EXPECT_FALSE(kneectl::parse_override(".a=1").has_value());
  EXPECT_FALSE(kneectl::parse_override("a b=1").has_value());
}

TEST(EditDistance, Levenshtein) {
  EXPECT_EQ(kneectl::edit_distance("", ""), 0u);
  EXPECT_EQ(kneectl::edit_distance("kp", "kp"), 0u);
  EXPECT_EQ(kneectl::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(kneectl::edit_distance("mas_kg", "mass_kg"), 1u);
  EXPECT_EQ(kneectl::edit_distance("abc", ""), 3u);
  EXPECT_EQ(kneectl::edit_distance("", "abcd"), 4u);
}

}  // namespace
