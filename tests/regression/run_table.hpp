// Helpers of the regression tests: run the real knee_sim binary, read its CSV
// (or an answer file) into columns, read the band file, and compute the
// figures of spec §8 from the CSV alone. Test code only: it allocates, does
// I/O and reports problems as strings for the gtest message.
//
// The figures are computed here from the written CSV rather than taken from
// kneectl_sim's RunMetrics on purpose: the test then checks what a user of
// knee_sim actually gets, with a second, independent implementation of each
// figure (scripts/make_reproduction.py is the third, and uses the same
// definitions, listed in metric()).
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

namespace kneectl::regression {

// A CSV held column-wise. text[c][r] keeps the field as written, values[c][r]
// its parsed double (NaN when it does not parse).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> text;
  std::vector<std::vector<double>> values;

  [[nodiscard]] std::size_t rows() const { return values.empty() ? 0 : values.front().size(); }
  // Index of a column by name; throws std::runtime_error if it is missing.
  [[nodiscard]] std::size_t column(const std::string& name) const;
  [[nodiscard]] const std::vector<double>& col(const std::string& name) const { return values[column(name)]; }
};

// Parses CSV text (header line + rows). Throws std::runtime_error with the
// offending line number when a row has the wrong number of fields.
[[nodiscard]] Table parse_csv(const std::string& csv_text, const std::string& what);
[[nodiscard]] Table read_csv_file(const std::string& path);

struct SimRun {
  int exit_code = -1;
  std::string command;
  std::string stdout_text;
  std::string stderr_text;
};

// Runs KNEECTL_KNEE_SIM --config KNEECTL_SOURCE_DIR/config/paper.yaml, with
// --set controller.scheduler.type=<scenario> unless scenario is "paper",
// then `extra_args` (appended as given; the caller quotes them).
[[nodiscard]] SimRun run_knee_sim(const std::string& scenario, const std::string& extra_args = "");
// Runs KNEECTL_KNEE_SIM --config KNEECTL_SOURCE_DIR/config/<config_file> as it is.
[[nodiscard]] SimRun run_knee_sim_config(const std::string& config_file);

// One line of tests/data/paper_bands.psv.
struct Band {
  std::string id;
  std::string scenario;
  std::string source;  // "spec8" or "project"
  std::string figure;
  std::string paper;
  double low;   // -inf when unbounded
  double high;  // +inf when unbounded
  std::string unit;
  [[nodiscard]] bool reported_only() const;
  [[nodiscard]] bool exact() const { return low == high; }
  [[nodiscard]] bool contains(double value) const { return value >= low && value <= high; }  // NaN: false
  [[nodiscard]] std::string describe() const;  // "[0.93, 0.975]", "<= 1", "== 30", "reported"
};

// gtest prints parameters into ctest names; keep it short and readable.
void PrintTo(const Band& band, std::ostream* os);

[[nodiscard]] std::vector<Band> read_bands(const std::string& path);
[[nodiscard]] std::string bands_path();

// A figure computed from a run's CSV. value is NaN when the run does not have
// it (e.g. no FES->motor switch in stage 3); note says where/when, if useful.
struct Figure {
  double value;
  std::string note;
};

// Definitions (identical in scripts/make_reproduction.py):
//   rms_error_deg          sqrt(mean(error_deg^2)) over every row
//   fatigue_min_from_30s   min of fatigue over rows with t_s >= 30
//   fatigue_max_from_30s   max of fatigue over rows with t_s >= 30
//   fatigue_min, fatigue_estimate_min   min over every row
//   fatigue_end            fatigue in the last row
//   first_fes_to_motor_s   t_s of the first row with mode 1 whose previous row has mode 2
//   motor_to_fes_count     rows with mode 2 whose previous row has mode 1
//   motor_to_fes_<n>_s     t_s of the n-th such row (n from 1)
//   stage<n>_fes_to_motor_s  t_s of the first FES->motor row with stage == n-1
//   switch_count           rows whose mode differs from the previous row's
//   max_error_from_5s_deg  max |error_deg| over rows with t_s >= 5
// Throws std::runtime_error for an unknown id.
[[nodiscard]] Figure metric(const Table& run, const std::string& id);

}  // namespace kneectl::regression
