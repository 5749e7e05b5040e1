// Spec §8 end to end: runs the real knee_sim binary on config/paper.yaml (and
// its fes_only / robot_only variants), reads the CSV it writes and checks
// every band of tests/data/paper_bands.psv, one ctest per line. The measured
// value is in every failure message and, for passing tests, on stdout and in
// the test's XML properties (ctest -V or --output-junit shows it).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "run_table.hpp"

namespace kneectl::regression {
namespace {

constexpr const char* kSpecHeader =
    "t_s,ref_deg,theta_deg,error_deg,omega_deg_s,activation,fatigue,fatigue_estimate,u_fes,current_mA,"
    "tau_motor_Nm,tau_fes_Nm,tau_passive_Nm,tau_gravity_Nm,mode,stage,status,fault,fatigue_std,"
    "disturbance_estimate_Nm";
constexpr std::size_t kPaperRows = 10001;  // ticks 0 … 10000 (spec §6, §8)

struct CachedRun {
  SimRun sim;
  Table table;
  std::string parse_error;
};

// One knee_sim run per (scenario, integrator) and process (~50 ms with rk4).
const CachedRun& scenario_run(const std::string& scenario, const std::string& integrator = "rk4") {
  static std::map<std::string, CachedRun> cache;
  const std::string key = scenario + "/" + integrator;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  CachedRun r;
  r.sim = run_knee_sim(scenario, integrator == "rk4" ? "" : "--integrator " + integrator);
  try {
    r.table = parse_csv(r.sim.stdout_text, "knee_sim stdout (" + key + ")");
  } catch (const std::exception& e) {
    r.parse_error = e.what();
  }
  return cache.emplace(key, std::move(r)).first->second;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// ---- the runs themselves ---------------------------------------------------------

class ScenarioRun : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioRun, ExitsZeroWithSpecHeaderAndAllRows) {
  const CachedRun& r = scenario_run(GetParam());
  ASSERT_EQ(r.sim.exit_code, 0) << r.sim.command << "\nstderr:\n" << r.sim.stderr_text;
  ASSERT_TRUE(r.parse_error.empty()) << r.parse_error;
  const std::string header_line = r.sim.stdout_text.substr(0, r.sim.stdout_text.find('\n'));
  EXPECT_EQ(header_line, kSpecHeader);
  EXPECT_EQ(r.table.rows(), kPaperRows);
  for (std::size_t c = 0; c < r.table.header.size(); ++c)
    for (std::size_t row = 0; row < r.table.rows(); ++row) {
      // The observer has no uncertainty estimate: its fatigue_std is "nan" on every row (issue 15),
      // and no disturbance state: disturbance_estimate_Nm is "nan" too (issue 24).
      if (r.table.header[c] == "fatigue_std" || r.table.header[c] == "disturbance_estimate_Nm") {
        ASSERT_EQ(r.table.text[c][row], "nan") << "row " << row;
        continue;
      }
      ASSERT_TRUE(std::isfinite(r.table.values[c][row]))
          << "column " << r.table.header[c] << " row " << row << ": '" << r.table.text[c][row] << "'";
    }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ScenarioRun, ::testing::Values("paper", "fes_only", "robot_only"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// ---- one test per band line -------------------------------------------------------

class Spec8Band : public ::testing::TestWithParam<Band> {};

void check_band(const Band& band, const std::string& integrator) {
  const CachedRun& r = scenario_run(band.scenario, integrator);
  ASSERT_EQ(r.sim.exit_code, 0) << r.sim.command << "\nstderr:\n" << r.sim.stderr_text;
  ASSERT_TRUE(r.parse_error.empty()) << r.parse_error;
  const Figure f = metric(r.table, band.id);
  const std::string unit = band.unit == "-" ? "" : " " + band.unit;
  const std::string line = band.scenario + " (" + integrator + ") " + band.id + " = " + fmt(f.value) + unit +
                           (f.note.empty() ? "" : " (" + f.note + ")") + "; band " + band.describe() +
                           "; paper " + band.paper;
  ::testing::Test::RecordProperty("measured", fmt(f.value));
  ::testing::Test::RecordProperty("band", band.describe());
  std::printf("%s\n", line.c_str());
  if (band.reported_only()) {
    // No band: the figure must exist and be finite; its value is the report.
    EXPECT_TRUE(std::isfinite(f.value)) << line;
    return;
  }
  if (band.exact()) {
    // "exactly": the CSV writes t_s = k / 100 in shortest round-trip form, so
    // the tick of the switch is compared without tolerance.
    EXPECT_EQ(f.value, band.low) << line;
  } else {
    EXPECT_TRUE(band.contains(f.value)) << line;
  }
}

std::string band_test_name(const ::testing::TestParamInfo<Band>& p) { return p.param.scenario + "_" + p.param.id; }

// The default integrator (rk4, 10 substeps), as config/paper.yaml runs.
TEST_P(Spec8Band, Holds) { check_band(GetParam(), "rk4"); }
INSTANTIATE_TEST_SUITE_P(Bands, Spec8Band, ::testing::ValuesIn(read_bands(bands_path())), band_test_name);

#if defined(KNEECTL_TEST_CVODE)
// The same bands with knee_sim --integrator cvode (spec §6: the reference
// integrator must tell the same story).
class Spec8BandCvode : public ::testing::TestWithParam<Band> {};
TEST_P(Spec8BandCvode, Holds) { check_band(GetParam(), "cvode"); }
INSTANTIATE_TEST_SUITE_P(BandsCvode, Spec8BandCvode, ::testing::ValuesIn(read_bands(bands_path())), band_test_name);
#endif

// ---- knee_sim's own summary agrees with its CSV -------------------------------------

// Value after `"key": ` in knee_sim's --summary-json output (NaN if absent).
double json_number(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\": ";
  const std::size_t at = json.find(needle);
  if (at == std::string::npos) return NAN;
  return std::strtod(json.c_str() + at + needle.size(), nullptr);
}

// The summary a user reads (stderr / --summary-json, from kneectl_sim's
// RunMetrics) must say what the CSV says: RMS, fatigue window and every switch.
TEST(PaperSummaryJson, AgreesWithFiguresFromTheCsv) {
  const std::string json_path = ::testing::TempDir() + "kneectl_regression_summary.json";
  const SimRun sim = run_knee_sim("paper", "--summary-json '" + json_path + "'");
  ASSERT_EQ(sim.exit_code, 0) << sim.command << "\nstderr:\n" << sim.stderr_text;
  const Table table = parse_csv(sim.stdout_text, "knee_sim stdout");
  std::FILE* f = std::fopen(json_path.c_str(), "rb");
  ASSERT_NE(f, nullptr) << "knee_sim did not write " << json_path;
  std::string json;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) json.append(buf, n);
  std::fclose(f);
  std::remove(json_path.c_str());

  const double rel = 1e-12;  // same doubles, summed in the same order or not
  const double rms = metric(table, "rms_error_deg").value;
  EXPECT_NEAR(json_number(json, "rms_error_deg"), rms, rel * rms) << json;
  EXPECT_EQ(json_number(json, "fatigue_min_in_window"), metric(table, "fatigue_min_from_30s").value) << json;
  EXPECT_EQ(json_number(json, "fatigue_max_in_window"), metric(table, "fatigue_max_from_30s").value) << json;
  EXPECT_EQ(json_number(json, "max_abs_error_after_ramp_deg"), metric(table, "max_error_from_5s_deg").value)
      << "knee_sim's ramp end should be the paper's 5 s\n" << json;

  std::vector<double> csv_switch_ticks;
  const std::vector<double>& mode = table.col("mode");
  for (std::size_t r = 1; r < mode.size(); ++r)
    if (mode[r] != mode[r - 1]) csv_switch_ticks.push_back(static_cast<double>(r));
  std::vector<double> json_switch_ticks;
  for (std::size_t at = json.find("\"tick\": "); at != std::string::npos; at = json.find("\"tick\": ", at + 1))
    json_switch_ticks.push_back(std::strtod(json.c_str() + at + 8, nullptr));
  EXPECT_EQ(json_switch_ticks, csv_switch_ticks) << json;
}

// spec §8 also lists the reference run's mode changes as tick indices. This
// is tighter than the bands (it pins the first switch to one tick); it fails
// together with the answer-file test when behaviour changes on purpose.
TEST(PaperReferenceRun, ModeChangesAtTheSpecTicks) {
  const CachedRun& r = scenario_run("paper");
  ASSERT_EQ(r.sim.exit_code, 0) << r.sim.command << "\nstderr:\n" << r.sim.stderr_text;
  ASSERT_TRUE(r.parse_error.empty()) << r.parse_error;
  std::vector<std::size_t> ticks;
  const std::vector<double>& mode = r.table.col("mode");
  for (std::size_t k = 1; k < mode.size(); ++k)
    if (mode[k] != mode[k - 1]) ticks.push_back(k);
  EXPECT_EQ(ticks, (std::vector<std::size_t>{2762, 3000, 4000, 6000, 7000, 9000, 10000}));
}

// ---- the figure definitions on a hand-made run ---------------------------------------

TEST(FigureDefinitions, OnASyntheticRun) {
  // mode: 2 2 1 | 2 1 1 | 2 ; stage: 0 0 0 | 1 1 1 | 2   (3 rows per "stage")
  const Table run = parse_csv(
      "t_s,error_deg,fatigue,fatigue_estimate,mode,stage\n"
      "0,3,1,1,2,0\n"
      "0.5,-4,0.99,0.99,2,0\n"
      "1,0,0.98,0.98,1,0\n"
      "1.5,0,0.97,0.97,2,1\n"
      "2,0,0.96,0.96,1,1\n"
      "2.5,0,0.97,0.97,1,1\n"
      "3,0,0.975,0.975,2,2\n",
      "synthetic");
  EXPECT_DOUBLE_EQ(metric(run, "rms_error_deg").value, std::sqrt(25.0 / 7.0));
  EXPECT_EQ(metric(run, "first_fes_to_motor_s").value, 1.0);
  EXPECT_EQ(metric(run, "motor_to_fes_count").value, 2.0);
  EXPECT_EQ(metric(run, "motor_to_fes_1_s").value, 1.5);
  EXPECT_EQ(metric(run, "motor_to_fes_2_s").value, 3.0);
  EXPECT_TRUE(std::isnan(metric(run, "motor_to_fes_3_s").value));
  EXPECT_EQ(metric(run, "stage2_fes_to_motor_s").value, 2.0);
  EXPECT_TRUE(std::isnan(metric(run, "stage3_fes_to_motor_s").value));
  EXPECT_EQ(metric(run, "switch_count").value, 4.0);
  EXPECT_EQ(metric(run, "fatigue_end").value, 0.975);
  EXPECT_EQ(metric(run, "fatigue_min").value, 0.96);
  // No row at t >= 5 s (or >= 30 s): the figure is missing (NaN), so any band fails.
  EXPECT_TRUE(std::isnan(metric(run, "max_error_from_5s_deg").value));
  EXPECT_TRUE(std::isnan(metric(run, "fatigue_min_from_30s").value));
  EXPECT_THROW(static_cast<void>(metric(run, "no_such_figure")), std::runtime_error);

  const Band band{"x", "paper", "spec8", "", "", 0.93, 0.975, "-"};
  EXPECT_TRUE(band.contains(0.93));
  EXPECT_TRUE(band.contains(0.975));
  EXPECT_FALSE(band.contains(0.9751));
  EXPECT_FALSE(band.contains(NAN));
}

// ---- the band file itself ---------------------------------------------------------

// Pins the spec8 lines of the band file to docs/spec.md §8 as printed, so the band
// file cannot be widened (or a figure dropped) without this test failing too.
TEST(BandFile, Spec8LinesAreExactlyTheSpecBands) {
  constexpr double inf = INFINITY;
  using Key = std::tuple<std::string, std::string, double, double>;  // scenario, id, low, high
  const std::set<Key> spec8 = {
      {"paper", "rms_error_deg", -inf, 1.0},
      {"paper", "fatigue_min_from_30s", 0.93, 0.975},
      {"paper", "fatigue_max_from_30s", 0.93, 0.975},
      {"paper", "first_fes_to_motor_s", 25.0, 30.0},
      {"paper", "motor_to_fes_count", 3.0, 3.0},
      {"paper", "motor_to_fes_1_s", 30.0, 30.0},
      {"paper", "motor_to_fes_2_s", 60.0, 60.0},
      {"paper", "motor_to_fes_3_s", 90.0, 90.0},
      {"paper", "stage2_fes_to_motor_s", 40.0, 40.0},
      {"paper", "stage3_fes_to_motor_s", 69.0, 73.0},
      {"fes_only", "fatigue_end", 0.87, 0.93},
      {"paper", "max_error_from_5s_deg", -inf, inf},
  };
  std::set<Key> in_file;
  for (const Band& b : read_bands(bands_path()))
    if (b.source == "spec8") in_file.insert({b.scenario, b.id, b.low, b.high});
  EXPECT_EQ(in_file, spec8) << "tests/data/paper_bands.psv no longer matches docs/spec.md section 8";
}

// The project's own robot_only bound: tighter than the paper's PDT figure.
TEST(BandFile, RobotOnlyBoundIsStated) {
  bool found = false;
  for (const Band& b : read_bands(bands_path())) {
    if (b.scenario == "robot_only" && b.id == "rms_error_deg") {
      found = true;
      EXPECT_LE(b.high, 0.5) << "robot_only must hold the knee well under the paper's 0.79 deg";
    }
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace kneectl::regression
