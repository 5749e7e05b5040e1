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
// - t_s, mode, stage: integers in disguise, exact.
struct ColumnTolerance {
  const char* name;
  double abs_tol;
};
constexpr ColumnTolerance kTolerances[] = {
    {"t_s", 0.0},          {"ref_deg", 1e-6},      {"theta_deg", 1e-6},        {"error_deg", 1e-6},
    {"omega_deg_s", 1e-5}, {"activation", 1e-9},   {"fatigue", 1e-9},          {"fatigue_estimate", 1e-9},
    {"u_fes", 1e-9},       {"current_mA", 1e-7},   {"tau_motor_Nm", 1e-6},     {"tau_fes_Nm", 1e-6},
    {"tau_passive_Nm", 1e-6}, {"tau_gravity_Nm", 1e-6}, {"mode", 0.0},          {"stage", 0.0},
};

std::string answer_path() { return KNEECTL_SOURCE_DIR "/tests/data/paper_answer.csv"; }

TEST(PaperAnswer, KneeSimMatchesAnswerFileColumnByColumn) {
  const SimRun sim = run_knee_sim("paper");
  ASSERT_EQ(sim.exit_code, 0) << sim.command << "\nstderr:\n" << sim.stderr_text;
  const Table fresh = parse_csv(sim.stdout_text, "knee_sim stdout");
  const Table answer = read_csv_file(answer_path());

  ASSERT_EQ(fresh.header, answer.header) << "CSV header differs from " << answer_path();
  ASSERT_EQ(fresh.rows(), answer.rows()) << "row count differs from " << answer_path();
  ASSERT_EQ(std::size(kTolerances), answer.header.size()) << "a column has no stated tolerance";

  bool any_failure = false;
  std::string first_offence;
  std::string report = "column               tolerance    worst |deviation|  at row (t_s)\n";
  for (const ColumnTolerance& ct : kTolerances) {
    const std::size_t c = answer.column(ct.name);
    const std::vector<double>& a = answer.values[c];
    const std::vector<double>& f = fresh.values[c];
    double worst = 0.0;
    std::size_t worst_row = 0;
    for (std::size_t r = 0; r < a.size(); ++r) {
      const double dev = std::fabs(f[r] - a[r]);
      // NaN in either file counts as an offence (dev is NaN, comparisons false).
      const bool bad = !(dev <= ct.abs_tol);
      if (!(dev <= worst)) {  // also takes a NaN deviation, reported as inf
        worst = std::isnan(dev) ? INFINITY : dev;
        worst_row = r;
      }
      if (bad && first_offence.empty()) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "first offence: row %zu (t_s = %s), column %s: answer %s, knee_sim %s, |dev| %.3g > %.3g",
                      r + 1, answer.text[0][r].c_str(), ct.name, answer.text[c][r].c_str(), fresh.text[c][r].c_str(),
                      dev, ct.abs_tol);
        first_offence = buf;
      }
      any_failure = any_failure || bad;
    }
    char line[160];
    std::snprintf(line, sizeof line, "%-20s %-12.3g %-18.3g %zu (%s)%s\n", ct.name, ct.abs_tol, worst, worst_row + 1,
                  answer.text[0][worst_row].c_str(), worst > ct.abs_tol ? "  <-- over tolerance" : "");
    report += line;
    RecordProperty(std::string("worst_") + ct.name, std::to_string(worst));
  }
  // Rows are numbered as data rows from 1 (row 1 = t_s 0), i.e. file line - 1.
  std::printf("%s", report.c_str());
  EXPECT_FALSE(any_failure) << first_offence << "\n"
                            << report
                            << "If the change is intended, run scripts/regenerate_answers.sh and review the diff.";
}

}  // namespace
}  // namespace kneectl::regression
