// knee_sweep end to end (the real binary on config/paper.yaml) and the sweep
// library's generator: shards and job counts do not change a byte, a row
// equals knee_sim run with the row's values, failures are rows, and a bad
// sweep file is exit 3 with one line naming its key.
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app_test_support.hpp"
#include "sim/sweep.hpp"

namespace {

namespace fs = std::filesystem;
using namespace kneectl::test;  // app_test_support.hpp and process.hpp

const std::string kKneeSweep = KNEE_SWEEP_PATH;
const std::string kKneeSim = KNEE_SIM_PATH;
constexpr double kKillAfterS = 300.0;  // a hang fails the test; not a timing check

// Short runs keep the suite quick; the draws are the example.
const std::string kShortRun = "simulation.duration_s=40";
constexpr const char* kCohort =
    "seed: 7\n"
    "samples: 5\n"
    "parameters:\n"
    "  plant.muscle.fatigue_tau_s: {normal: {mean: 29.17, sd: 5}, min: 10, max: 60}\n"
    "  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n"
    "  plant.muscle.recovery_tau_s: {lognormal: {median: 48, sigma: 0.3}}\n"
    "  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}\n";

std::string write_file(const std::string& name, const std::string& text) {
  return kneectl::test::write_work_file(name, text);
}

ProcessResult knee_sweep(const std::vector<std::string>& args) { return kneectl::test::run_app(kKneeSweep, args); }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::uint64_t index_of(const std::string& row) {
  std::uint64_t i = 0;
  std::from_chars(row.data(), row.data() + row.size(), i);
  return i;
}

// Plain cells (the rows compared here hold no quoted cell).
std::vector<std::string> cells_of(const std::string& row) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(row);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!row.empty() && row.back() == ',') out.emplace_back();
  return out;
}

std::size_t column(const std::string& header, const std::string& name) {
  const std::vector<std::string> h = cells_of(header);
  return static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin());
}

TEST(KneeSweep, ShardsSortedAreTheUnshardedRunByteForByte) {
  const std::string sweep = write_file("cohort.yaml", kCohort);
  const ProcessResult all = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  const std::vector<std::string> all_lines = lines_of(all.out);
  ASSERT_EQ(all_lines.size(), 1u + 10u);  // header, 2 grid points x 5 samples
  std::vector<std::string> union_rows;
  for (int i = 0; i < 3; ++i) {
    const ProcessResult part = knee_sweep(
        {"--config", kPaper, "--sweep", sweep, "--set", kShortRun, "--shard", std::to_string(i) + "/3"});
    ASSERT_EQ(part.exit_code, 0) << part.err;
    const std::vector<std::string> lines = lines_of(part.out);
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(lines[0], all_lines[0]);
    union_rows.insert(union_rows.end(), lines.begin() + 1, lines.end());
  }
  std::sort(union_rows.begin(), union_rows.end(),
            [](const std::string& a, const std::string& b) { return index_of(a) < index_of(b); });
  std::string merged = all_lines[0] + "\n";
  for (const std::string& r : union_rows) merged += r + "\n";
  EXPECT_EQ(merged, all.out);
}

TEST(KneeSweep, JobsDoNotChangeAByte) {
  const std::string sweep = write_file("cohort_jobs.yaml", kCohort);
  const ProcessResult one = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun, "--jobs", "1"});
  const ProcessResult two = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun, "--jobs", "2"});
  const ProcessResult three = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun, "--jobs", "3"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(two.exit_code, 0) << two.err;
  ASSERT_EQ(three.exit_code, 0) << three.err;
  EXPECT_FALSE(one.out.empty());
  EXPECT_EQ(one.out, two.out);
  EXPECT_EQ(one.out, three.out);
}

// The sweep's integrator (rk4-adaptive by default; "base": the base file's,
// rk4 with 10 substeps) against knee_sim with the same one.
// Each test writes files of its own name: ctest runs the three at once.
void expect_row_is_knee_sim(const std::vector<std::string>& sweep_integrator, const std::string& sim_integrator) {
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string sweep = write_file("cohort_row_" + test + ".yaml", kCohort);
  std::vector<std::string> args{"--config", kPaper, "--sweep", sweep, "--set", kShortRun};
  args.insert(args.end(), sweep_integrator.begin(), sweep_integrator.end());
  const ProcessResult r = knee_sweep(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_GE(lines.size(), 8u);
  const std::string& header = lines[0];
  const std::vector<std::string> row = cells_of(lines[7]);  // index 6: the second grid point
  const char* keys[] = {"plant.muscle.fatigue_tau_s", "plant.muscle.c0", "plant.muscle.recovery_tau_s",
                        "controller.scheduler.fatigue_threshold"};
  std::vector<std::string> argv{kKneeSim, "--config", kPaper, "--set", kShortRun, "--integrator", sim_integrator};
  for (const char* k : keys) {
    argv.push_back("--set");
    argv.push_back(std::string(k) + "=" + row.at(column(header, k)));
  }
  EXPECT_EQ(row.at(column(header, "controller.scheduler.fatigue_threshold")), "0.95");
  const std::string json_path = (kWork / ("row6_" + test + ".json")).string();
  argv.push_back("--summary-json");
  argv.push_back(json_path);
  const ProcessResult sim = run_process(argv, kKillAfterS);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::ifstream in(json_path);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* name : {"rms_error_deg", "max_abs_error_deg", "ise_rad2_s", "iae_rad_s", "fatigue_end",
                           "stimulation_charge_mC", "motor_energy_J", "fes_duty_fraction"}) {
    const std::string key = std::string("\"") + name + "\": ";
    const std::size_t at = json.find(key);
    ASSERT_NE(at, std::string::npos) << name;
    const std::size_t from = at + key.size();
    const std::string value = json.substr(from, json.find_first_of(",\n}", from) - from);
    EXPECT_EQ(row.at(column(header, name)), value) << name;  // the same shortest text: the same double
  }
  EXPECT_EQ(row.at(column(header, "status")), "completed");
}

TEST(KneeSweep, ARowIsKneeSimWithTheRowsValues) { expect_row_is_knee_sim({}, "rk4-adaptive"); }
TEST(KneeSweep, ARowIsKneeSimWithTheRowsValuesOnTheBasesIntegrator) {
  expect_row_is_knee_sim({"--integrator", "base"}, "rk4");
}
TEST(KneeSweep, ARowIsKneeSimWithTheRowsValuesOneScenarioAtATime) {
  expect_row_is_knee_sim({"--scalar"}, "rk4-adaptive");
}

TEST(KneeSweep, RunsDirHoldsEachScenariosKneeSimCsv) {
  const std::string sweep =
      write_file("runs_dir.yaml", "parameters:\n  controller.fes_pid.kp: {grid: [1.87, 2.5]}\n");
  const fs::path dir = kWork / "runs";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const ProcessResult r = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun, "--runs-dir", dir.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Every tick of the batched run is knee_sim's with the sweep's default integrator.
  const ProcessResult sim = run_process({kKneeSim, "--config", kPaper, "--set", kShortRun, "--set",
                                         "controller.fes_pid.kp=2.5", "--integrator", "rk4-adaptive"}, kKillAfterS);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::ifstream in(dir / "scenario_1.csv", std::ios::binary);
  const std::string csv((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(csv.empty());
  EXPECT_TRUE(csv == sim.out);
  EXPECT_TRUE(fs::exists(dir / "scenario_0.csv"));
  // Without the option no per-run file is written.
  const ProcessResult plain = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun});
  ASSERT_EQ(plain.exit_code, 0);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
}

TEST(KneeSweep, AFailingScenarioIsARowAndTheSweepGoesOn) {
  // 1 deg/s of allowed knee speed: the ramp faults the supervisor at once.
  const std::string sweep =
      write_file("faulting.yaml", "parameters:\n  controller.safety.max_speed_deg_s: {grid: [1, 200]}\n");
  const ProcessResult r = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 3u);
  const std::size_t status = column(lines[0], "status");
  EXPECT_EQ(cells_of(lines[1]).at(status), "fault");
  EXPECT_NE(cells_of(lines[1]).at(status + 1).find("safety fault 8"), std::string::npos) << lines[1];
  EXPECT_EQ(cells_of(lines[2]).at(status), "completed");
  EXPECT_NE(r.err.find("1 failed"), std::string::npos) << r.err;
}

TEST(KneeSweep, AValueTheConfigRefusesInCombinationIsAnInvalidRow) {
  // Each alone is a valid current; 30 mA of saturation is below a 40 mA threshold.
  const std::string sweep = write_file(
      "invalid_combination.yaml",
      "parameters:\n  plant.stimulator.threshold_current_mA: {grid: [18.1, 40]}\n"
      "  plant.stimulator.saturation_current_mA: {grid: [30]}\n");
  const ProcessResult r = knee_sweep({"--config", kPaper, "--sweep", sweep, "--set", kShortRun});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[1].find(",completed,"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find(",invalid,"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("saturation"), std::string::npos) << lines[2];
}

struct BadSweep {
  const char* name;
  const char* text;
  const char* expected;  // in the one error line
};

TEST(KneeSweep, BadSweepFilesAreExit3WithOneLineNamingTheKey) {
  const BadSweep cases[] = {
      {"unknown_top", "seed: 1\nsample: 3\nparameters:\n  plant.muscle.c0: {grid: [90]}\n", ":2: sample: unknown key"},
      {"no_parameters", "seed: 1\n", "parameters: required key is missing"},
      {"bad_sd", "parameters:\n  plant.muscle.c0: {normal: {mean: 90, sd: 0}}\n",
       ":2: parameters.plant.muscle.c0.normal.sd: expected a finite number > 0"},
      {"missing_sd", "parameters:\n  plant.muscle.c0: {normal: {mean: 90}}\n", "parameters.plant.muscle.c0.normal.sd: required"},
      {"two_kinds", "parameters:\n  plant.muscle.c0: {grid: [1], uniform: {min: 1, max: 2}}\n", "parameters.plant.muscle.c0: expected only one"},
      {"unknown_config_key", "parameters:\n  plant.muscle.c00: {grid: [90]}\n",
       ":2: parameters.plant.muscle.c00: unknown key (did you mean plant.muscle.c0?)"},
      {"grid_out_of_range", "parameters:\n  controller.scheduler.fatigue_threshold: {grid: [0.9, 2]}\n",
       "parameters.controller.scheduler.fatigue_threshold: expected a finite number"},
      {"random_on_choice", "parameters:\n  controller.scheduler.type: {uniform: {min: 0, max: 1}}\n",
       "parameters.controller.scheduler.type: a random draw needs a number key"},
      {"no_mass", "parameters:\n  plant.muscle.c0: {normal: {mean: 90, sd: 1}, min: 200, max: 300}\n",
       "parameters.plant.muscle.c0: min/max keep"},
      {"too_many", "samples: 1000000\nparameters:\n  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n"
                   "  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}\n",
       "samples: grid points x samples = 2 x 1000000 is more than the limit of 1000000 scenarios"},
      {"samples_without_draws", "samples: 3\nparameters:\n  plant.muscle.c0: {grid: [90]}\n", "samples: expected 1"},
      {"not_yaml", "parameters: [\n", "not valid YAML"},
      {"two_documents", "parameters:\n  plant.muscle.c0: {grid: [90]}\n---\nparameters:\n  plant.muscle.c0: {grid: [91]}\n",
       "a second YAML document"},
      {"duplicate", "parameters:\n  plant.muscle.c0: {grid: [90]}\n  plant.muscle.c0: {grid: [91]}\n",
       ":3: parameters.plant.muscle.c0: duplicate key"},
  };
  for (const BadSweep& c : cases) {
    const std::string sweep = write_file(std::string("bad_") + c.name + ".yaml", c.text);
    const std::string out = (kWork / (std::string("bad_") + c.name + ".csv")).string();
    fs::remove(out);
    const ProcessResult r = knee_sweep({"--config", kPaper, "--sweep", sweep, "--out", out});
    EXPECT_EQ(r.exit_code, 3) << c.name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name;
    EXPECT_FALSE(fs::exists(out)) << c.name;
    ASSERT_FALSE(r.err.empty()) << c.name;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << c.name << ": more than one line: " << r.err;
    EXPECT_EQ(r.err.rfind("knee_sweep: " + sweep, 0), 0u) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err;
  }
}

TEST(KneeSweep, UsageErrorsAreExit2) {
  const std::string sweep = write_file("usage.yaml", "parameters:\n  plant.muscle.c0: {grid: [90]}\n");
  for (const char* shard : {"3/3", "1/0", "a/2", "1", "-1/2"}) {
    const ProcessResult r = knee_sweep({"--config", kPaper, "--sweep", sweep, "--shard", shard});
    EXPECT_EQ(r.exit_code, 2) << shard << ": " << r.err;
    EXPECT_TRUE(r.out.empty());
  }
}

TEST(SweepDraws, DependOnlyOnSeedAndIndexAndStayInBounds) {
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kCohort, "cohort.yaml");
  ASSERT_EQ(spec.scenario_count(), 10u);
  for (std::uint64_t i = 0; i < spec.scenario_count(); ++i) {
    const kneectl::ScenarioDraw a = kneectl::draw_scenario(spec, i);
    const kneectl::ScenarioDraw b = kneectl::draw_scenario(spec, i);
    ASSERT_EQ(a.values.size(), 4u);
    for (std::size_t k = 0; k < a.values.size(); ++k) EXPECT_EQ(a.values[k].value, b.values[k].value);
    const double tau = std::stod(a.values[0].value);
    EXPECT_GE(tau, 10.0);
    EXPECT_LE(tau, 60.0);
    const double c0 = std::stod(a.values[1].value);
    EXPECT_GT(c0, 70.0);
    EXPECT_LT(c0, 120.0);
    EXPECT_EQ(a.values[3].value, i < 5 ? "0.9" : "0.95");  // the last grid parameter varies slowest over samples
    // Common random numbers: sample j is the same patient at both grid points.
    const kneectl::ScenarioDraw other = kneectl::draw_scenario(spec, (i + 5) % 10);
    EXPECT_EQ(a.values[0].value, other.values[0].value);
    EXPECT_EQ(a.seed, other.seed);
  }
  // A different seed, different patients.
  kneectl::SweepSpec reseeded = spec;
  reseeded.seed = 8;
  EXPECT_NE(kneectl::draw_scenario(reseeded, 0).values[0].value, kneectl::draw_scenario(spec, 0).values[0].value);
}

TEST(SweepDraws, TheGeneratorsMomentsMatchTheirDistributions) {
  // 200,000 draws; the tolerances are 5 standard errors of each estimate.
  constexpr int n = 200'000;
  std::uint64_t state = 12345;
  double sum = 0, sum_sq = 0, usum = 0;
  for (int i = 0; i < n; ++i) {
    const double z = kneectl::sweep_rng::standard_normal(state);
    sum += z;
    sum_sq += z * z;
    const double u = kneectl::sweep_rng::uniform_open(state);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    usum += u;
  }
  const double mean = sum / n;
  const double var = sum_sq / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(usum / n, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / n));
}

}  // namespace

namespace {

// The summary columns in docs/sweep.md's order (the figures come from the
// summary table of run_metrics.hpp, placed by their sweep column).
TEST(SweepHeader, SummaryColumnsInTheDocumentedOrder) {
  const kneectl::SweepSpec spec =
      kneectl::load_sweep_text("parameters:\n  controller.fes_pid.kp: {grid: [1.5]}\n", "s.yaml");
  EXPECT_EQ(kneectl::sweep_csv_header(spec),
            "index,seed,controller.fes_pid.kp,status,reason,rows,rms_error_deg,max_abs_error_deg,"
            "max_abs_error_after_ramp_deg,ise_rad2_s,iae_rad_s,itae_rad_s2,fatigue_min_in_window,"
            "fatigue_max_in_window,fatigue_end,stimulation_charge_mC,motor_energy_J,fes_duty_fraction,"
            "max_abs_error_handover_deg,mode_switches,first_switch_t_s,fault,fault_t_s");
}

}  // namespace
