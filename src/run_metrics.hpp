// Summary figures of one run (spec §8), accumulated tick by tick from the
// same values the CSV writes (make_csv_row), so a figure recomputed from the
// CSV agrees with it. add() allocates only when the mode switches.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "csv_writer.hpp"
#include "kneectl/closed_loop.hpp"

namespace kneectl {

struct MetricsOptions {
  double ramp_end_s = 0.0;               // max |error| is also reported for t >= this
  double fatigue_window_start_s = 30.0;  // fatigue min/max over t >= this (spec §8)
};

// A mode change at `tick` (the first tick in the new mode).
struct ModeSwitch {
  std::uint64_t tick = 0;
  double t_s = 0.0;
  Mode from = Mode::fes;
  Mode to = Mode::motor;
};

[[nodiscard]] const char* direction_name(const ModeSwitch& s) noexcept;  // "FES->motor" or "motor->FES"

struct RunSummary {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t rows = 0;
  double rms_error_deg = nan;
  double max_abs_error_deg = nan;
  double max_abs_error_t_s = nan;
  double ramp_end_s = 0.0;
  double max_abs_error_after_ramp_deg = nan;  // NaN when no row has t >= ramp_end_s
  double max_abs_error_after_ramp_t_s = nan;
  double fatigue_window_start_s = 30.0;
  double fatigue_min_in_window = nan;  // NaN when no row has t >= fatigue_window_start_s
  double fatigue_max_in_window = nan;
  double fatigue_end = nan;  // at the last row
  double t_end_s = nan;
  std::vector<ModeSwitch> switches;
};

class RunMetrics {
 public:
  explicit RunMetrics(const MetricsOptions& options = {});

  void add(const TickRecord<double>& record);
  void add(const CsvRow& row, std::uint64_t tick, bool mode_changed);

  [[nodiscard]] RunSummary summary() const;

 private:
  MetricsOptions options_;
  RunSummary s_;
  double sum_sq_error_ = 0.0;
  int previous_mode_ = 0;
};

// Human-readable, several lines, each ending in '\n'.
[[nodiscard]] std::string format_summary_text(const RunSummary& summary);
// One JSON object; NaN figures are null. `status` is added as "status".
[[nodiscard]] std::string format_summary_json(const RunSummary& summary, std::string_view status = "completed");

}  // namespace kneectl
