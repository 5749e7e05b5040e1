// knee_tune end to end (the real binary on config/paper.yaml) and the tuning
// library's failure costs. The printed gains must load back: fed to knee_sim
// through --set they reproduce the reported cost.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app_test_support.hpp"
#include "config/config_loader.hpp"
#include "sim/tuning.hpp"

namespace {

namespace fs = std::filesystem;
using namespace kneectl::test;  // app_test_support.hpp and process.hpp

const std::string kKneeTune = KNEE_TUNE_PATH;
const std::string kKneeSim = KNEE_SIM_PATH;
// Small caps keep the suite quick; the full search is docs/tuning.md's.
const std::string kSmallCap = "25";

ProcessResult knee_tune(const std::vector<std::string>& args) { return kneectl::test::run_app(kKneeTune, args); }

// The number after `key` in `text`, up to one of `ends`; NaN when key is absent.
double number_after(const std::string& text, const std::string& key, const char* ends) {
  const std::size_t at = text.find(key);
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t from = at + key.size();
  return parse_double(text.substr(from, text.find_first_of(ends, from) - from));
}

// The number after "# <label>: " in knee_tune's stdout.
double comment_figure(const std::string& out, const std::string& label) {
  return number_after(out, "# " + label + ": ", " ");
}

// A number member of knee_sim's summary JSON.
double json_figure(const std::string& json, const std::string& key) {
  return number_after(json, "\"" + key + "\": ", ",\n}");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Tuned {
  double kp, ki, kd;
};

Tuned gains_from_yaml(const std::string& out, const std::string& pid) {
  const YAML::Node root = YAML::Load(out);
  const YAML::Node g = root["controller"][pid];
  return {g["kp"].as<double>(), g["ki"].as<double>(), g["kd"].as<double>()};
}

TEST(KneeTune, FesLoopWithASmallCapPrintsValidYamlAndNeverGetsWorse) {
  const ProcessResult r = knee_tune({"--config", kPaper, "--loop", "fes", "--max-evals", kSmallCap});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("evaluations"), std::string::npos) << r.err;  // progress is on stderr
  const YAML::Node root = YAML::Load(r.out);
  ASSERT_TRUE(root.IsMap()) << r.out;
  ASSERT_EQ(root.size(), 1u) << r.out;
  ASSERT_EQ(root["controller"].size(), 1u) << r.out;  // fes_pid only
  const Tuned g = gains_from_yaml(r.out, "fes_pid");
  EXPECT_GE(g.kp, 0.0);
  EXPECT_GE(g.ki, 0.0);
  EXPECT_GE(g.kd, 0.0);
  const double before = comment_figure(r.out, "cost before");
  const double after = comment_figure(r.out, "cost after");
  ASSERT_TRUE(std::isfinite(before)) << r.out;
  ASSERT_TRUE(std::isfinite(after)) << r.out;
  EXPECT_LE(after, before) << r.out;
  EXPECT_GT(after, 0.0) << r.out;
}

TEST(KneeTune, SameInputSameStdout) {
  const std::vector<std::string> args{"--config", kPaper, "--loop", "fes", "--max-evals", kSmallCap, "--quiet"};
  const ProcessResult a = knee_tune(args);
  const ProcessResult b = knee_tune(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(a.out, b.out);
  EXPECT_TRUE(a.err.empty()) << a.err;  // --quiet
}

// The printed gains through knee_sim --set give the reported "after" cost.
void expect_knee_sim_reproduces(const std::string& loop, const std::string& scheduler, const std::string& pid,
                                const std::vector<std::string>& extra_tune_args, const std::string& json_key) {
  std::vector<std::string> args{"--config", kPaper, "--loop", loop, "--max-evals", kSmallCap, "--quiet"};
  args.insert(args.end(), extra_tune_args.begin(), extra_tune_args.end());
  const ProcessResult t = knee_tune(args);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const Tuned g = gains_from_yaml(t.out, pid);
  const double after = comment_figure(t.out, "cost after");

  fs::create_directories(kWork);
  const fs::path json_path = kWork / ("knee_tune_" + loop + "_summary.json");
  const std::string key = "controller." + pid + ".";
  const ProcessResult s = kneectl::test::run_app(
      kKneeSim, {"--config", kPaper, "--set", "controller.scheduler.type=" + scheduler, "--set",
       key + "kp=" + YAML::Load(t.out)["controller"][pid]["kp"].as<std::string>(), "--set",
       key + "ki=" + YAML::Load(t.out)["controller"][pid]["ki"].as<std::string>(), "--set",
       key + "kd=" + YAML::Load(t.out)["controller"][pid]["kd"].as<std::string>(), "--summary-json",
       json_path.string()});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const double sim_cost = json_figure(read_text(json_path), json_key);
  EXPECT_NEAR(sim_cost, after, 1e-12 * std::abs(after)) << t.out;
  EXPECT_GE(g.kp, 0.0);
}

TEST(KneeTune, FesGainsFedBackToKneeSimGiveTheReportedCost) {
  expect_knee_sim_reproduces("fes", "fes_only", "fes_pid", {}, "ise_rad2_s");
}

TEST(KneeTune, MotorGainsFedBackToKneeSimGiveTheReportedIae) {
  expect_knee_sim_reproduces("motor", "motor_only", "motor_pid", {"--cost", "iae"}, "iae_rad_s");
}

TEST(KneeTune, WindowedMotorLoopNeverGetsWorse) {
  const ProcessResult r =
      knee_tune({"--config", kPaper, "--loop", "motor", "--window-s", "5:100", "--max-evals", kSmallCap, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LE(comment_figure(r.out, "cost after"), comment_figure(r.out, "cost before")) << r.out;
  EXPECT_NE(r.out.find("t in [5, 100)"), std::string::npos) << r.out;
}

TEST(KneeTune, ReportsTheRunAsConfiguredAndCanSearchIt) {
  // Tuned with the motor off, the FES gains are also scored in paper.yaml's pdt run.
  const ProcessResult r = knee_tune({"--config", kPaper, "--loop", "fes", "--max-evals", "5", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("with controller.scheduler.type=fes_only"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# as configured (scheduler pdt, not searched): cost before: "), std::string::npos) << r.out;
  // --as-configured searches the pdt run itself (hand-overs included).
  const ProcessResult h =
      knee_tune({"--config", kPaper, "--loop", "motor", "--as-configured", "--max-evals", "5", "--quiet"});
  ASSERT_EQ(h.exit_code, 0) << h.err;
  EXPECT_NE(h.out.find("with controller.scheduler.type=pdt"), std::string::npos) << h.out;
  EXPECT_EQ(h.out.find("# as configured"), std::string::npos) << h.out;
  EXPECT_LE(comment_figure(h.out, "cost after"), comment_figure(h.out, "cost before")) << h.out;
}

struct BadCase {
  std::vector<std::string> args;
  int exit_code;
};

TEST(KneeTune, BadInputIsOneLineAndNothingOnStdout) {
  const fs::path bad_yaml = kWork / "knee_tune_bad.yaml";
  fs::create_directories(kWork);
  std::ofstream(bad_yaml) << "plant: [1, 2\n";
  const std::vector<BadCase> cases{
      {{"--config", kPaper, "--loop", "knee"}, 2},
      {{"--config", kPaper}, 2},                                   // --loop missing
      {{"--loop", "fes"}, 2},                                      // --config missing
      {{"--config", kPaper, "--loop", "fes", "--cost", "mse"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "5"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "a:b"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "10:5"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "-1:5"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "5:nan"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--window-s", "200:300"}, 2},  // after the 100 s run
      {{"--config", kPaper, "--loop", "fes", "--set", "no-equals-sign"}, 2},
      {{"--config", kPaper, "--loop", "fes", "--max-evals", "-3"}, 2},
      {{"--config", (kWork / "missing.yaml").string(), "--loop", "fes"}, 3},
      {{"--config", bad_yaml.string(), "--loop", "fes"}, 3},
      {{"--config", kPaper, "--loop", "fes", "--set", "controller.fes_pid.kp=abc"}, 3},
      {{"--config", kPaper, "--loop", "motor", "--set", "controller.no_such_key=1"}, 3},
  };
  for (const BadCase& c : cases) {
    std::string joined;
    for (const std::string& a : c.args) joined += a + " ";
    const ProcessResult r = knee_tune(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << joined << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << joined << "\n" << r.out;
    EXPECT_EQ(count_lines(r.err), 1u) << joined << "\n" << r.err;
  }
}

// ---- the library: a failing run is a large finite cost, never a crash ------------------------

kneectl::Scenario paper_for(kneectl::TuneLoop loop) {
  return kneectl::load_scenario(kPaper, {{"controller.scheduler.type", kneectl::scheduler_for(loop)}});
}

TEST(Tuning, PaperGainsRunCleanly) {
  const kneectl::Scenario s = paper_for(kneectl::TuneLoop::fes);
  const kneectl::Evaluation ev = kneectl::evaluate_gains(s, kneectl::TuneLoop::fes, kneectl::gains_of(s, kneectl::TuneLoop::fes),
                                                         kneectl::TuneCost::ise, {});
  EXPECT_TRUE(ev.ok) << ev.failure;
  EXPECT_GT(ev.cost, 0.0);
  EXPECT_LT(ev.cost, kneectl::kFailureCost);
  EXPECT_DOUBLE_EQ(ev.cost, ev.summary.ise_rad2_s);
}

TEST(Tuning, FailuresAreLargeFiniteCosts) {
  const kneectl::Scenario s = paper_for(kneectl::TuneLoop::motor);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // NaN, infinite and negative gains are rejected without a run.
  for (const kneectl::PidGains<double>& g : {kneectl::PidGains<double>{nan, 1.0, 1.0},
                                             kneectl::PidGains<double>{1.0, inf, 1.0},
                                             kneectl::PidGains<double>{-1.0, 1.0, 1.0}}) {
    const kneectl::Evaluation ev = kneectl::evaluate_gains(s, kneectl::TuneLoop::motor, g, kneectl::TuneCost::ise, {});
    EXPECT_FALSE(ev.ok) << g.kp << " " << g.ki << " " << g.kd;
    EXPECT_FALSE(ev.failure.empty());
    EXPECT_EQ(ev.cost, 2.0 * kneectl::kFailureCost);
  }
  // Huge gains are no failure: the supervisor's 40 N m cap holds the torque.
  const kneectl::Evaluation capped =
      kneectl::evaluate_gains(s, kneectl::TuneLoop::motor, {1e9, 1e9, 1e9}, kneectl::TuneCost::ise, {});
  EXPECT_TRUE(capped.ok) << capped.failure;
}

TEST(Tuning, ASafetyFaultIsALargeCostThatFallsWithTheTimeItComes) {
  // The ramp (12 deg/s) trips a 10 deg/s speed limit early, a 5 deg/s one earlier.
  const auto faulted_cost = [](const std::string& max_speed) {
    const kneectl::Scenario s = kneectl::load_scenario(
        kPaper, {{"controller.scheduler.type", "motor_only"}, {"controller.safety.max_speed_deg_s", max_speed}});
    const kneectl::Evaluation ev = kneectl::evaluate_gains(s, kneectl::TuneLoop::motor,
                                                           kneectl::gains_of(s, kneectl::TuneLoop::motor),
                                                           kneectl::TuneCost::ise, {});
    EXPECT_FALSE(ev.ok);
    EXPECT_NE(ev.failure.find("safety fault"), std::string::npos) << ev.failure;
    EXPECT_TRUE(std::isfinite(ev.cost));
    EXPECT_GT(ev.cost, kneectl::kFailureCost);
    EXPECT_LE(ev.cost, 2.0 * kneectl::kFailureCost);
    return ev.cost;
  };
  EXPECT_GE(faulted_cost("5"), faulted_cost("10"));
}

TEST(Tuning, ZeroEvaluationCapReturnsTheStart) {
  const kneectl::Scenario s = paper_for(kneectl::TuneLoop::fes);
  kneectl::TuneOptions o{};
  o.max_evaluations = 0;
  const kneectl::TuneResult r = kneectl::tune_loop(s, o);
  EXPECT_EQ(r.evaluations, 1u);
  EXPECT_EQ(r.best.kp, r.start.kp);
  EXPECT_EQ(r.after.cost, r.before.cost);
}

}  // namespace
