// The kneectl_sim loader called directly: what paper.yaml loads into, how
// errors are located, and the small helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <algorithm>
#include <set>
#include <sstream>
#include <string>

#include "config/config_loader.hpp"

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
  // paper.yaml under fes_only without the scheduler's dwell/period/threshold
  std::string paper = read_text(kConfigDir / "paper.yaml");
  const std::size_t type_at = paper.find("type: pdt");
  ASSERT_NE(type_at, std::string::npos);
  paper.replace(type_at, 9, "type: fes_only");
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

// ---- the schema table: each kind of row, with the keys that exist ---------------------
namespace sc = kneectl::schema;

std::string paper_text() { return read_text(kConfigDir / "paper.yaml"); }

std::string problem_of(const std::string& text, const std::vector<kneectl::Override>& overrides = {}) {
  try {
    static_cast<void>(kneectl::load_scenario_text(text, "t.yaml", overrides));
  } catch (const kneectl::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigSchema, TableIsConsistent) {
  std::set<std::string_view> paths;
  std::set<std::string_view> sections;
  for (const sc::Key& k : sc::config_schema()) {
    SCOPED_TRACE(std::string(k.path));
    EXPECT_TRUE(paths.insert(k.path).second) << "twice";
    for (std::size_t dot = k.path.find('.'); dot != std::string_view::npos; dot = k.path.find('.', dot + 1))
      sections.insert(k.path.substr(0, dot));
    EXPECT_NE(k.store, nullptr);
    EXPECT_FALSE(k.description.empty());
    EXPECT_EQ(k.type == sc::Type::choice, !k.options.empty());
    const sc::Presence& p = k.presence;
    if (p.kind == sc::Presence::Kind::same_as) {
      EXPECT_TRUE(paths.count(p.text) == 1) << "same_as must name an earlier key: " << p.text;
    }
    if (p.kind == sc::Presence::Kind::required_if) {
      EXPECT_NE(p.when, nullptr);
      EXPECT_FALSE(p.text.empty());
    }
    if (p.kind == sc::Presence::Kind::fallback || p.kind == sc::Presence::Kind::required_if) {
      if (k.type == sc::Type::choice) {
        bool found = false;
        for (const sc::Option& o : k.options) found = found || o.name == p.text;
        EXPECT_TRUE(found) << "default " << p.text << " is not an option";
      } else if (k.type != sc::Type::boolean) {
        EXPECT_TRUE(k.range.contains(p.value)) << "default " << p.value << " out of its own range";
      }
    }
  }
  for (const std::string_view section : sections) EXPECT_EQ(paths.count(section), 0u) << section << " is both";
  for (const sc::KeyAlias& a : sc::config_key_aliases()) EXPECT_TRUE(sections.count(a.new_path) == 1) << a.new_path;
  EXPECT_EQ(kneectl::config_key_paths().size(), paths.size());
}

TEST(ConfigSchema, RangesOpenAndClosed) {
  // open (0, 1): mu_min; closed [0, 1]: fatigue_threshold; > 0; >= 0
  for (const char* bad : {"0", "1", "-1e-300"})
    EXPECT_NE(problem_of(paper_text(), {{"plant.muscle.mu_min", bad}}).find("in (0, 1), got"), std::string::npos) << bad;
  EXPECT_EQ(problem_of(paper_text(), {{"plant.muscle.mu_min", "0.999"}}), "");
  for (const char* ok : {"0", "1", "0.5"})
    EXPECT_EQ(problem_of(paper_text(), {{"controller.scheduler.fatigue_threshold", ok}}), "") << ok;
  EXPECT_NE(problem_of(paper_text(), {{"controller.scheduler.fatigue_threshold", "1.0000001"}}).find("in [0, 1]"),
            std::string::npos);
  EXPECT_NE(problem_of(paper_text(), {{"plant.shank.mass_kg", "0"}}).find("> 0, got \"0\""), std::string::npos);
  EXPECT_EQ(problem_of(paper_text(), {{"controller.scheduler.dwell_s", "0"}}), "");  // >= 0 takes 0
  EXPECT_EQ(sc::closed(0, 1).text(), "in [0, 1]");
  EXPECT_EQ(sc::open(0, 1).text(), "in (0, 1)");
  EXPECT_EQ(sc::open_closed(0, 130).text(), "in (0, 130]");
  EXPECT_EQ(sc::gt(0).text(), "> 0");
  EXPECT_EQ(sc::le(130).text(), "<= 130");
  EXPECT_EQ(sc::any().text(), "");
}

TEST(ConfigSchema, RequiredAndDefaults) {
  std::string text = paper_text();
  const std::size_t at = text.find("initial_state:");
  const std::size_t end = text.find("simulation:");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, end - at);  // every initial_state key has a default
  const kneectl::Scenario s = kneectl::load_scenario_text(text, "t.yaml");
  EXPECT_EQ(s.initial.fatigue, 1.0);
  EXPECT_EQ(s.initial.activation, 0.0);
  EXPECT_TRUE(s.loop.initial_state == kneectl::ClosedLoopConfig<double>{}.initial_state);
  // same_as: the observer's model defaults to the plant's
  const kneectl::Scenario t = kneectl::load_scenario_text(paper_text(), "t.yaml", {{"plant.muscle.fatigue_tau_s", "12.5"}});
  EXPECT_EQ(t.loop.controller.observer.fatigue_tau_s, 12.5);
}

TEST(ConfigSchema, RequiredOnlyWhen) {
  // reference keys by reference type
  EXPECT_NE(problem_of(paper_text(), {{"controller.reference.type", "ramp"}})
                .find("controller.reference.slope_deg_s: required key is missing (required when "
                      "controller.reference.type is ramp)"),
            std::string::npos);
  const kneectl::Scenario s = kneectl::load_scenario_text(
      paper_text(), "t.yaml", {{"controller.reference.type", "ramp"}, {"controller.reference.slope_deg_s", "6"}});
  EXPECT_EQ(s.loop.controller.reference.type, kneectl::ReferenceType::ramp);
  EXPECT_EQ(s.loop.controller.reference.slope_rad_s, 6.0 * (std::numbers::pi / 180.0));  // the loader multiplies by pi/180
  EXPECT_EQ(s.loop.controller.reference.offset_rad, 0.0);  // not needed, not given: 0
}

TEST(ConfigSchema, DegreesBecomeRadians) {
  const kneectl::Scenario s = kneectl::load_scenario_text(paper_text(), "t.yaml", {{"controller.reference.target_deg", "45"}});
  EXPECT_EQ(s.loop.controller.reference.target_rad, 45.0 * (std::numbers::pi / 180.0));
}

TEST(ConfigSchema, Counts) {
  EXPECT_EQ(kneectl::load_scenario_text(paper_text(), "t.yaml", {{"simulation.substeps", "+7"}}).loop.substeps, 7u);
  for (const char* bad : {"2.5", "0", "-1", "1000001", "1e3", "\"3\""})
    EXPECT_NE(problem_of(paper_text(), {{"simulation.substeps", bad}}).find("expected a whole number in [1, 1000000]"),
              std::string::npos)
        << bad;
}

TEST(ConfigSchema, Enumerations) {
  const kneectl::Scenario s = kneectl::load_scenario_text(
      paper_text(), "t.yaml",
      {{"controller.transfer", "reset"}, {"controller.fatigue_source", "plant"}, {"simulation.integrator", "cvode"}});
  EXPECT_EQ(s.loop.controller.transfer, kneectl::TransferPolicy::reset);
  EXPECT_EQ(s.loop.fatigue_source, kneectl::FatigueSource::plant);
  EXPECT_EQ(s.integrator, kneectl::Integrator::cvode);
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_NE(problem_of(paper_text(), {{"controller.fatigue_source", "observr"}}).find("did you mean observer?"),
            std::string::npos);
}

TEST(ConfigSchema, OptionalKeyAbsentMeansOff) {
  EXPECT_FALSE(kneectl::load_scenario_text(paper_text(), "t.yaml").cvode_max_steps.has_value());
  const kneectl::Scenario s = kneectl::load_scenario_text(paper_text(), "t.yaml", {{"simulation.cvode.max_steps", "5000"}});
  ASSERT_TRUE(s.cvode_max_steps.has_value());
  EXPECT_EQ(*s.cvode_max_steps, 5000u);
}

TEST(ConfigSchema, DeprecatedMotorNamesWarn) {
  std::string text = paper_text();
  const std::size_t at = text.find("  motor_pid:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "  robot_pid:");
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const kneectl::Scenario s = kneectl::load_scenario_text(text, "paper.yaml", {{"controller.scheduler.type", "robot_only"}});
  EXPECT_EQ(s.loop.controller.scheduler.type, kneectl::SchedulerType::robot_only);
  EXPECT_EQ(s.loop.controller.motor_pid.gains.kp, 231.17);
  EXPECT_EQ(s.warnings, (std::vector<std::string>{
                            "paper.yaml:" + std::to_string(line) + ": controller.robot_pid: deprecated alias of controller.motor_pid",
                            "paper.yaml: --set controller.scheduler.type: robot_only is a deprecated alias of motor_only"}));
  EXPECT_TRUE(kneectl::load_scenario_text(paper_text(), "paper.yaml").warnings.empty());
}

// The kinds of keys the open issues add, each one row, in a table of their own
// (their fields do not exist yet, so these rows fill test variables).
enum class AntiWindup : std::uint8_t { none, conditional, back_calculation };
struct Upcoming {
  double max_current_mA = 0;
  std::optional<double> max_torque_rate_Nm_s;
  double theta_min_rad = 0;
  bool derivative_on_measurement = true;
  AntiWindup anti_windup = AntiWindup::back_calculation;
  std::uint64_t seed = 7;
};
Upcoming upcoming;
constexpr sc::Option kAntiWindup[] = {
    {"none", AntiWindup::none}, {"conditional", AntiWindup::conditional}, {"back_calculation", AntiWindup::back_calculation}};
#define UPCOMING(member) [](kneectl::Scenario&) -> auto& { return upcoming.member; }
// clang-format off
const sc::Key kUpcoming[] = {
  sc::number ("controller.safety.max_current_mA",            UPCOMING(max_current_mA),            "mA",    sc::fallback(100.0),      sc::open_closed(0, 130), "stimulator current limit"),
  sc::number ("controller.safety.max_torque_rate_Nm_s",      UPCOMING(max_torque_rate_Nm_s),      "N m/s", sc::off(),                sc::gt(0),               "motor torque slew limit; absent: none"),
  sc::angle  ("controller.safety.theta_min_deg",             UPCOMING(theta_min_rad),             "deg",   sc::fallback(-10.0),      sc::closed(-90, 180),    "lowest knee angle"),
  sc::boolean("controller.fes_pid.derivative_on_measurement", UPCOMING(derivative_on_measurement),          sc::fallback(false),                               "D term on -theta instead of the error"),
  sc::choice ("controller.motor_pid.anti_windup",            UPCOMING(anti_windup),               kAntiWindup, sc::fallback("none"),                          "integrator anti-windup"),
  sc::count  ("faults.seed",                                 UPCOMING(seed),                               sc::fallback(0),          sc::any(),               "fault injection seed"),
};
// clang-format on
#undef UPCOMING

kneectl::Scenario load_upcoming(const std::string& text, const std::vector<kneectl::Override>& overrides = {}) {
  upcoming = Upcoming{};
  return sc::load_with_schema(text, "u.yaml", overrides, kUpcoming);
}

TEST(ConfigSchema, UpcomingKindsAreOneRowEach) {
  static_cast<void>(load_upcoming("controller: {}\n"));
  EXPECT_EQ(upcoming.max_current_mA, 100.0);
  EXPECT_FALSE(upcoming.max_torque_rate_Nm_s.has_value());
  EXPECT_EQ(upcoming.theta_min_rad, -10.0 * (std::numbers::pi / 180.0));
  EXPECT_FALSE(upcoming.derivative_on_measurement);
  EXPECT_EQ(upcoming.anti_windup, AntiWindup::none);
  EXPECT_EQ(upcoming.seed, 0u);

  static_cast<void>(load_upcoming(
      "controller:\n  safety:\n    max_current_mA: 130\n    max_torque_rate_Nm_s: 50\n    theta_min_deg: 5\n"
      "  fes_pid:\n    derivative_on_measurement: true\n  motor_pid:\n    anti_windup: back_calculation\n"
      "faults:\n  seed: 42\n"));
  EXPECT_EQ(upcoming.max_current_mA, 130.0);
  ASSERT_TRUE(upcoming.max_torque_rate_Nm_s.has_value());
  EXPECT_EQ(*upcoming.max_torque_rate_Nm_s, 50.0);
  EXPECT_EQ(upcoming.theta_min_rad, 5.0 * (std::numbers::pi / 180.0));
  EXPECT_TRUE(upcoming.derivative_on_measurement);
  EXPECT_EQ(upcoming.anti_windup, AntiWindup::back_calculation);
  EXPECT_EQ(upcoming.seed, 42u);

  const auto problem = [](const std::string& key, const std::string& value) {
    try {
      static_cast<void>(load_upcoming("controller: {}\n", {{key, value}}));
    } catch (const kneectl::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(problem("controller.safety.max_current_mA", "130.5"),
            "u.yaml: --set controller.safety.max_current_mA: expected a finite number in (0, 130], got \"130.5\"");
  EXPECT_EQ(problem("controller.fes_pid.derivative_on_measurement", "yes"),
            "u.yaml: --set controller.fes_pid.derivative_on_measurement: expected true or false, got \"yes\"");
  EXPECT_EQ(problem("controller.fes_pid.derivative_on_measurement", "\"true\""),
            "u.yaml: --set controller.fes_pid.derivative_on_measurement: expected true or false, got \"true\"");
  EXPECT_NE(problem("controller.motor_pid.anti_windup", "conditonal").find("did you mean conditional?"), std::string::npos);
  EXPECT_NE(problem("faults.seed", "-1").find("expected a whole number, got \"-1\""), std::string::npos);
  EXPECT_NE(problem("controller.safety.theta_min_deg", "200").find("in [-90, 180]"), std::string::npos);
  EXPECT_NE(problem("controller.safety.max_curent_mA", "1").find("did you mean controller.safety.max_current_mA?"),
            std::string::npos);
}

TEST(ConfigSchema, ReferenceHasEveryKey) {
  const std::string md = kneectl::config_reference_markdown();
  for (const std::string_view key : kneectl::config_key_paths())
    EXPECT_NE(md.find("| `" + std::string(key) + "` |"), std::string::npos) << key;
  EXPECT_NE(md.find("| `controller.robot_pid.*` | `controller.motor_pid.*` |"), std::string::npos);
}

// Inputs yaml-cpp 0.7 loops on (issue 11) end with one error.
TEST(ConfigLoader, InputsThatLoopYamlCpp07AreErrors) {
  for (const char* text : {",", "  a: 1\n, ", "[:", "{:", "&a ,", "plant: {}\n...\n,"}) {
    EXPECT_THROW(static_cast<void>(kneectl::load_scenario_text(text, "t.yaml")), kneectl::ConfigError) << text;
    EXPECT_THROW(static_cast<void>(kneectl::load_scenario_text(paper_text(), "t.yaml", {{"controller.fes_pid.kp", text}})),
                 kneectl::ConfigError)
        << text;
  }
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

TEST(ConfigLoader, AKeyHoldingALineBreakStillGivesOneLine) {
  // Fuzz finding F-loader-1: the key path was echoed raw.
  try {
    (void)kneectl::load_scenario_text("\"a\\nb\": 1\n", "k.yaml");
    FAIL() << "accepted";
  } catch (const kneectl::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a\\x0ab"), std::string::npos) << e.what();
  }
}

// ---- extends: -------------------------------------------------------------------
// A file of its own in a scratch directory under the build tree.
fs::path extends_dir() {
  const fs::path d = fs::path(KNEECTL_BINARY_DIR) / "extends";
  fs::create_directories(d / "sub");
  return d;
}

fs::path write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string load_error(const fs::path& p) {
  try {
    static_cast<void>(kneectl::load_scenario(p.string()));
  } catch (const kneectl::ConfigError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(ConfigExtends, ShortConfigsLoadAsPaperWithTheirDifferences) {
  const kneectl::Scenario paper = kneectl::load_scenario((kConfigDir / "paper.yaml").string());
  const kneectl::Scenario fes = kneectl::load_scenario((kConfigDir / "fes_only.yaml").string());
  EXPECT_EQ(fes.loop.controller.scheduler.type, kneectl::SchedulerType::fes_only);
  EXPECT_EQ(fes.loop.plant.shank.mass_kg, paper.loop.plant.shank.mass_kg);
  EXPECT_EQ(fes.loop.controller.fes_pid.gains.kp, paper.loop.controller.fes_pid.gains.kp);
  EXPECT_EQ(fes.source, (kConfigDir / "fes_only.yaml").string());
  const kneectl::Scenario sine = kneectl::load_scenario((kConfigDir / "sine_tracking.yaml").string());
  EXPECT_EQ(sine.loop.duration_ticks, 6000u);
  EXPECT_EQ(sine.loop.controller.scheduler.type, kneectl::SchedulerType::pdt);
  EXPECT_EQ(sine.loop.controller.motor_pid.gains.ki, paper.loop.controller.motor_pid.gains.ki);
  // The short files are short.
  for (const char* name : {"fes_only.yaml", "sine_tracking.yaml"}) {
    const std::string text = read_text(kConfigDir / name);
    EXPECT_LE(std::count(text.begin(), text.end(), '\n'), 12) << name;
  }
}

TEST(ConfigExtends, NearestFileWinsAndPathsAreRelativeToTheFile) {
  const fs::path d = extends_dir();
  // The path is relative to the file that names it, not to the working directory.
  const fs::path paper_from_sub = fs::relative(kConfigDir / "paper.yaml", d / "sub");
  write(d / "sub" / "mid.yaml", "extends: " + paper_from_sub.string() + "\nplant:\n  shank:\n    mass_kg: 5\n");
  write(d / "top.yaml", "extends: sub/mid.yaml\nplant:\n  shank:\n    mass_kg: 6\n    com_distance_m: 0.4\n");
  const kneectl::Scenario s = kneectl::load_scenario((d / "top.yaml").string());
  EXPECT_EQ(s.loop.plant.shank.mass_kg, 6.0);
  EXPECT_EQ(s.loop.plant.shank.com_distance_m, 0.4);
  EXPECT_EQ(s.loop.plant.shank.inertia_kgm2, 0.769);
  const kneectl::Scenario m = kneectl::load_scenario((d / "sub" / "mid.yaml").string());
  EXPECT_EQ(m.loop.plant.shank.mass_kg, 5.0);
  // --set still wins over every file.
  const kneectl::Scenario o = kneectl::load_scenario((d / "top.yaml").string(), {{"plant.shank.mass_kg", "7"}});
  EXPECT_EQ(o.loop.plant.shank.mass_kg, 7.0);
}

TEST(ConfigExtends, ErrorsAreOneLineNamingTheChain) {
  const fs::path d = extends_dir();
  const std::string paper = read_text(kConfigDir / "paper.yaml");
  std::string bad_kp = paper;
  bad_kp.replace(bad_kp.find("kp: 1.87"), 8, "kp: abc ");
  write(d / "bad_parent.yaml", bad_kp);
  write(d / "child.yaml", "extends: bad_parent.yaml\n");
  write(d / "cycle_a.yaml", "extends: cycle_b.yaml\n");
  write(d / "cycle_b.yaml", "extends: ./cycle_a.yaml\n");
  write(d / "self.yaml", "extends: self.yaml\n");
  write(d / "missing.yaml", "extends: nowhere.yaml\n");
  write(d / "empty.yaml", "extends:\n");
  write(d / "list.yaml", "extends: [a.yaml]\n");
  write(d / "twice.yaml", "extends: a.yaml\nextends: b.yaml\n");
  write(d / "nested.yaml", "plant:\n  extends: paper.yaml\n");
  std::string unknown = paper;
  unknown.replace(unknown.find("mass_kg:"), 8, "mas_kg: ");
  write(d / "unknown_parent.yaml", unknown);
  write(d / "unknown_child.yaml", "extends: unknown_parent.yaml\n");
  for (int i = 1; i <= 9; ++i) write(d / ("chain" + std::to_string(i) + ".yaml"), "extends: chain" + std::to_string(i + 1) + ".yaml\n");
  write(d / "chain10.yaml", paper);
  const std::string D = d.string() + "/";
  const std::pair<const char*, std::string> cases[] = {
      {"child.yaml", D + "bad_parent.yaml:63: controller.fes_pid.kp: expected a finite number, got \"abc\" (" + D +
                         "child.yaml extends " + D + "bad_parent.yaml)"},
      {"cycle_a.yaml", D + "cycle_b.yaml:1: extends: makes a cycle: " + D + "cycle_a.yaml extends " + D +
                           "cycle_b.yaml extends " + D + "cycle_a.yaml"},
      {"self.yaml", D + "self.yaml:1: extends: makes a cycle: " + D + "self.yaml extends " + D + "self.yaml"},
      {"missing.yaml", D + "missing.yaml:1: extends: \"nowhere.yaml\" (" + D + "nowhere.yaml): cannot open"},
      {"empty.yaml", D + "empty.yaml:1: extends: expected the file this one extends"},
      {"list.yaml", D + "list.yaml:1: extends: expected the file this one extends"},
      {"twice.yaml", D + "twice.yaml:2: extends: duplicate key"},
      {"nested.yaml", D + "nested.yaml:2: plant.extends: unknown key"},
      {"unknown_child.yaml", D + "unknown_parent.yaml:5: plant.shank.mas_kg: unknown key"},
      {"chain1.yaml", D + "chain8.yaml:1: extends: a chain of more than 8 files: " + D + "chain1.yaml extends"},
  };
  for (const auto& [file, expected] : cases) {
    const std::string e = load_error(d / file);
    EXPECT_EQ(e.rfind(expected, 0), 0u) << file << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << file;
  }
  EXPECT_NE(load_error(d / "unknown_child.yaml").find("(" + D + "unknown_child.yaml extends " + D + "unknown_parent.yaml)"),
            std::string::npos);
  EXPECT_EQ(load_error(d / "chain3.yaml"), "(loaded)");  // 8 files: within the bound
}

// ---- reference.type: table --------------------------------------------------------
TEST(ConfigTable, PointsAreReadInTicksRelativeToTheFile) {
  const fs::path d = extends_dir();
  write(d / "sub" / "points.csv", "# comment\nt_s,angle_deg\n0,0\n\n0.5, 30\n2,30\r\n3.25,-10\n");
  const std::string paper_from_d = fs::relative(kConfigDir / "paper.yaml", d).string();
  write(d / "table.yaml", "extends: " + paper_from_d +
                              "\ncontroller:\n  reference:\n    type: table\n    table_file: sub/points.csv\n");
  const kneectl::Scenario s = kneectl::load_scenario((d / "table.yaml").string());
  ASSERT_NE(s.reference_table, nullptr);
  const kneectl::ReferenceTable<double>& t = *s.reference_table;
  ASSERT_EQ(t.count, 4u);
  EXPECT_EQ(t.tick[1], 50u);
  EXPECT_EQ(t.tick[3], 325u);
  EXPECT_EQ(t.angle_rad[1], 30.0 * std::numbers::pi / 180.0);
  EXPECT_EQ(s.loop.controller.reference.table, &t);
  const kneectl::Scenario copy = s;  // the copy's reference still points at live points
  EXPECT_EQ(copy.loop.controller.reference.table->count, 4u);
}

TEST(ConfigTable, BadTablesAreOneLineNamingFileLineAndKey) {
  const fs::path d = extends_dir();
  const std::string paper_from_d = fs::relative(kConfigDir / "paper.yaml", d).string();
  const auto config = [&](const std::string& name, const std::string& csv) {
    if (!csv.empty()) write(d / (name + ".csv"), csv);
    return write(d / (name + ".yaml"), "extends: " + paper_from_d +
                                           "\ncontroller:\n  reference:\n    type: table\n    table_file: " + name +
                                           ".csv\n");
  };
  std::string many = "t_s,angle_deg\n";
  for (int i = 0; i <= 1024; ++i) many += std::to_string(i) + ",1\n";
  const std::pair<fs::path, std::string> cases[] = {
      {config("t_text", "0,0\n1,abc\n"), "t_text.csv:2: expected t_s,angle_deg (two finite numbers), got \"1,abc\""},
      {config("t_order", "0,0\n2,1\n1,1\n"), "t_order.csv:3: expected times increasing"},
      {config("t_whole", "0,0\n0.015,1\n"), "t_whole.csv:2: expected a time that is a whole number of ticks"},
      {config("t_negative", "-1,0\n"), "t_negative.csv:1: expected a time >= 0 s"},
      {config("t_empty", "# nothing\n"), "t_empty.csv: no points"},
      {config("t_many", many), "t_many.csv:1026: more than 1024 points"},
      {config("t_missing", ""), "t_missing.csv: cannot open"},
  };
  for (const auto& [file, expected] : cases) {
    const std::string e = load_error(file);
    EXPECT_NE(e.find(file.string() + ":5: controller.reference.table_file: "), std::string::npos) << e;
    EXPECT_NE(e.find(expected), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  // type table without a file: the key is required.
  write(d / "t_nofile.yaml", "extends: " + paper_from_d + "\ncontroller:\n  reference:\n    type: table\n");
  EXPECT_NE(load_error(d / "t_nofile.yaml").find("controller.reference.table_file: required key is missing"),
            std::string::npos);
}

}  // namespace

// ---- issue 15: controller.model.*, controller.estimator.*, fatigue_source: estimator ----
namespace {

TEST(ConfigModel, EveryModelKeyDefaultsToItsPlantTwin) {
  const kneectl::Scenario s = kneectl::load_scenario_text(paper_text(), "paper.yaml");
  const auto& c = s.loop.controller;
  EXPECT_EQ(c.model.shank.mass_kg, s.loop.plant.shank.mass_kg);
  EXPECT_EQ(c.model.passive.d6, s.loop.plant.passive.d6);
  EXPECT_EQ(c.model.muscle.c2, s.loop.plant.muscle.c2);
  EXPECT_EQ(c.model.muscle.dynamics.recovery_tau_s, s.loop.plant.muscle.dynamics.recovery_tau_s);
  EXPECT_EQ(c.stimulator.saturation_current_mA, s.plant_stimulator.saturation_current_mA);
  EXPECT_EQ(c.observer.fatigue_tau_s, s.loop.plant.muscle.dynamics.fatigue_tau_s);
  EXPECT_FALSE(c.estimator.enabled);
  // Every plant.* key has its controller.model.* twin.
  for (const std::string_view path : kneectl::config_key_paths()) {
    if (path.substr(0, 6) != "plant.") continue;
    const std::string twin = "controller.model." + std::string(path.substr(6));
    EXPECT_NE(std::find(kneectl::config_key_paths().begin(), kneectl::config_key_paths().end(), twin),
              kneectl::config_key_paths().end())
        << twin;
  }
}

TEST(ConfigModel, TheModelDiffersWhereTheScenarioSaysSoAndTheObserverFollowsIt) {
  const kneectl::Scenario s = kneectl::load_scenario_text(
      paper_text(), "paper.yaml",
      {{"plant.muscle.fatigue_tau_s", "18"}, {"controller.model.muscle.c0", "90"}, {"controller.fatigue_source", "estimator"}});
  const auto& c = s.loop.controller;
  EXPECT_EQ(s.loop.plant.muscle.dynamics.fatigue_tau_s, 18.0);
  EXPECT_EQ(c.model.muscle.dynamics.fatigue_tau_s, 18.0);  // the default follows the plant key as given
  EXPECT_EQ(c.observer.fatigue_tau_s, 18.0);               // ... and the observer the model
  EXPECT_EQ(c.model.muscle.c0, 90.0);
  EXPECT_EQ(s.loop.plant.muscle.c0, 95.95);
  EXPECT_EQ(s.loop.fatigue_source, kneectl::FatigueSource::estimator);
  EXPECT_TRUE(c.estimator.enabled);
  const kneectl::Scenario t = kneectl::load_scenario_text(
      paper_text(), "paper.yaml", {{"plant.muscle.fatigue_tau_s", "18"}, {"controller.model.muscle.fatigue_tau_s", "29.17"}});
  EXPECT_EQ(t.loop.controller.observer.fatigue_tau_s, 29.17);
}

TEST(ConfigModel, BadModelAndEstimatorValuesAreOneLineNamingTheKey) {
  EXPECT_EQ(problem_of(paper_text(), {{"controller.model.shank.inertia_kgm2", "0"}}),
            "t.yaml: --set controller.model.shank.inertia_kgm2: expected a finite number > 0, got \"0\"");
  EXPECT_EQ(problem_of(paper_text(), {{"controller.estimator.angle_noise_deg", "-0.1"}}),
            "t.yaml: --set controller.estimator.angle_noise_deg: expected a finite number > 0, got \"-0.1\"");
  EXPECT_NE(problem_of(paper_text(), {{"controller.model.stimulator.saturation_current_mA", "10"}})
                .find("controller.model.stimulator.saturation_current_mA: expected a finite number > threshold_current_mA"),
            std::string::npos);
  EXPECT_NE(problem_of(paper_text(), {{"controller.fatigue_source", "kalman"}}).find("one of observer, plant, estimator"),
            std::string::npos);
  EXPECT_EQ(problem_of(paper_text(), {{"controller.fatigue_source", "estimator"}}), "");
}

}  // namespace
