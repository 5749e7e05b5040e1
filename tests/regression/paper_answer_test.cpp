// Answer-file test (SUNDIALS .out habit): the paper scenario's full knee_sim
// CSV is kept in tests/data/paper_answer.csv and every fresh run is compared
// to it column by column with the tolerance stated below. Any behaviour
// change then fails here, and scripts/regenerate_answers.sh turns it into a
// reviewed diff of the answer file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "run_table.hpp"

namespace kneectl::regression {
namespace {

// Absolute tolerance per column of spec §7's header; 0 means exact.
// - angles 1e-6 deg: ~60x tighter than the 1e-6 rad the spec's preamble asks
//   of an independent implementation; loose enough only for last-bit libm or
//   compiler differences accumulated over 10^5 RK4 substeps.
// - ω 1e-5 deg/s: ω swings to tens of deg/s at the hand-overs, so the same
//   relative precision needs one decade more.
// - activation, fatigue, fatigue_estimate, u_fes 1e-9 (dimensionless, in [0, 1]).
// - current 1e-7 mA (41.9 mA per unit u, so 1e-9 in u is 4e-8 mA).
// - torques 1e-6 N·m (they stay within ±30 N·m in the paper run).
// - t_s, mode, stage, status, fault: integers in disguise, exact.
// - fatigue_std 1e-9 like μ̂; the paper run's observer writes "nan" there (it
//   has no uncertainty estimate), and the same text on both sides matches.
// - disturbance_estimate_Nm 1e-9 N·m (issue 24); "nan" without the
//   disturbance state, as in the paper run.
struct ColumnTolerance {
  const char* name;
  double abs_tol;
};
constexpr ColumnTolerance kTolerances[] = {
    {"t_s", 0.0},          {"ref_deg", 1e-6},      {"theta_deg", 1e-6},        {"error_deg", 1e-6},
    {"omega_deg_s", 1e-5}, {"activation", 1e-9},   {"fatigue", 1e-9},          {"fatigue_estimate", 1e-9},
    {"u_fes", 1e-9},       {"current_mA", 1e-7},   {"tau_motor_Nm", 1e-6},     {"tau_fes_Nm", 1e-6},
    {"tau_passive_Nm", 1e-6}, {"tau_gravity_Nm", 1e-6}, {"mode", 0.0},          {"stage", 0.0},
    {"status", 0.0},       {"fault", 0.0},            {"fatigue_std", 1e-9},
    {"disturbance_estimate_Nm", 1e-9},
};

std::string answer_path() { return KNEECTL_SOURCE_DIR "/tests/data/paper_answer.csv"; }
// Issue 24: the tired patient's run (the estimator with its disturbance
// state), so that a wrong filter moves a switch tick, μ̂ or σ_μ here.
std::string tired_answer_path() { return KNEECTL_SOURCE_DIR "/tests/data/tired_patient_answer.csv"; }

struct Comparison {
  bool ok = true;
  std::string first_offence;  // empty when ok
  std::string report;         // one line per column: tolerance, worst deviation, where
};

// Column-by-column comparison under kTolerances. Rows are numbered as data
// rows from 1 (row 1 = t_s 0), i.e. file line − 1. A NaN on either side is an
// offence. Precondition: same header and row count (checked by the caller).
Comparison compare_to_answer(const Table& fresh, const Table& answer) {
  Comparison out;
  out.report = "column               tolerance    worst |deviation|  at row (t_s)\n";
  for (const ColumnTolerance& ct : kTolerances) {
    const std::size_t c = answer.column(ct.name);
    const std::vector<double>& a = answer.values[c];
    const std::vector<double>& f = fresh.values[c];
    double worst = 0.0;
    std::size_t worst_row = 0;
    for (std::size_t r = 0; r < a.size(); ++r) {
      const double dev = std::fabs(f[r] - a[r]);
      // NaN compares false: an offence, unless both sides are NaN written as the same text.
      const bool same_nan = std::isnan(f[r]) && std::isnan(a[r]) && fresh.text[c][r] == answer.text[c][r];
      const bool bad = !(dev <= ct.abs_tol) && !same_nan;
      if (!(dev <= worst) && !same_nan) {     // also takes a NaN deviation, reported as inf
        worst = std::isnan(dev) ? INFINITY : dev;
        worst_row = r;
      }
      if (bad && out.first_offence.empty()) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "first offence: row %zu (t_s = %s), column %s: answer %s, knee_sim %s, |dev| %.3g > %.3g", r + 1,
                      answer.text[0][r].c_str(), ct.name, answer.text[c][r].c_str(), fresh.text[c][r].c_str(), dev,
                      ct.abs_tol);
        out.first_offence = buf;
      }
      if (bad) out.ok = false;
    }
    char line[200];
    std::snprintf(line, sizeof line, "%-20s %-12.3g %-18.3g %zu (%s)%s\n", ct.name, ct.abs_tol, worst, worst_row + 1,
                  a.empty() ? "" : answer.text[0][worst_row].c_str(), worst > ct.abs_tol ? "  <-- over tolerance" : "");
    out.report += line;
  }
  return out;
}

// One run against one answer file: header, rows, a tolerance per column,
// then the column-by-column comparison with its printed report.
void expect_run_matches_answer(const SimRun& sim, const std::string& path, bool estimator_columns_are_numbers) {
  ASSERT_EQ(sim.exit_code, 0) << sim.command << "\nstderr:\n" << sim.stderr_text;
  const Table fresh = parse_csv(sim.stdout_text, "knee_sim stdout");
  const Table answer = read_csv_file(path);

  ASSERT_EQ(fresh.header, answer.header) << "CSV header differs from " << path;
  ASSERT_EQ(fresh.rows(), answer.rows()) << "row count differs from " << path;
  ASSERT_EQ(std::size(kTolerances), answer.header.size()) << "a column has no stated tolerance";
  // With the estimator its columns are numbers, not the observer's "nan".
  if (estimator_columns_are_numbers) {
    for (const char* name : {"fatigue_std", "disturbance_estimate_Nm"})
      for (const double v : answer.col(name)) ASSERT_TRUE(std::isfinite(v)) << name;
  }

  const Comparison cmp = compare_to_answer(fresh, answer);
  std::printf("%s", cmp.report.c_str());
  EXPECT_TRUE(cmp.ok) << cmp.first_offence << "\n"
                      << cmp.report
                      << "If the change is intended, run scripts/regenerate_answers.sh and review the diff.";
}

TEST(PaperAnswer, KneeSimMatchesAnswerFileColumnByColumn) {
  expect_run_matches_answer(run_knee_sim("paper"), answer_path(), false);
}

TEST(TiredPatientAnswer, KneeSimMatchesAnswerFileColumnByColumn) {
  expect_run_matches_answer(run_knee_sim_config("tired_patient.yaml"), tired_answer_path(), true);
}

// The comparison itself can fail: the answer file against perturbed copies.
TEST(PaperAnswer, ComparisonCatchesDeviationsJustOverTolerance) {
  const Table answer = read_csv_file(answer_path());
  ASSERT_GT(answer.rows(), 5000u);
  EXPECT_TRUE(compare_to_answer(answer, answer).ok);

  Table within = answer;
  within.values[answer.column("theta_deg")][4999] += 0.5e-6;
  within.values[answer.column("fatigue")][10] += 0.5e-9;
  EXPECT_TRUE(compare_to_answer(within, answer).ok) << compare_to_answer(within, answer).report;

  Table over = answer;
  over.values[answer.column("theta_deg")][4999] += 2e-6;
  const Comparison c1 = compare_to_answer(over, answer);
  EXPECT_FALSE(c1.ok);
  EXPECT_NE(c1.first_offence.find("row 5000 (t_s = 49.99), column theta_deg"), std::string::npos) << c1.first_offence;

  Table mode_flip = answer;
  mode_flip.values[answer.column("mode")][1234] = 3.0 - mode_flip.values[answer.column("mode")][1234];
  EXPECT_FALSE(compare_to_answer(mode_flip, answer).ok);

  Table not_a_number = answer;
  not_a_number.values[answer.column("tau_fes_Nm")][7] = NAN;
  const Comparison c2 = compare_to_answer(not_a_number, answer);
  EXPECT_FALSE(c2.ok);
  EXPECT_NE(c2.first_offence.find("column tau_fes_Nm"), std::string::npos) << c2.first_offence;
}

}  // namespace
}  // namespace kneectl::regression
