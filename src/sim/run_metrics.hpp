// Summary figures of one run (spec §8), accumulated tick by tick from the
// same values the CSV writes (make_csv_row), so a figure recomputed from the
// CSV agrees with it. add() allocates only when the mode switches.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/csv_writer.hpp"
#include "kneectl/closed_loop.hpp"

namespace kneectl {

struct MetricsOptions {
  double ramp_end_s = 0.0;               // max |error| is also reported for t >= this
  double fatigue_window_start_s = 30.0;  // fatigue min/max over t >= this (spec §8)
  // The error integrals (ISE, IAE, ITAE) count the ticks with
  // error_window_start_s <= t < error_window_end_s (knee_tune's --window-s).
  double error_window_start_s = 0.0;
  double error_window_end_s = std::numeric_limits<double>::infinity();
  // The hand-over error: max |error| over the ticks with t_switch <= t <
  // t_switch + handover_window_s after any mode switch.
  double handover_window_s = 1.0;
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
  // Integrals over time, each a left Riemann sum on the ticks: a row's value
  // is held until the next row's t (exact for the commands, which the plant
  // holds over the tick; the last row adds nothing). 0 with fewer than 2 rows.
  // The error in rad is error_deg · π/180 of the written row.
  double error_window_start_s = 0.0;
  double error_window_end_s = std::numeric_limits<double>::infinity();
  double ise_rad2_s = 0.0;   // ∫ e² dt over the error window (the paper's cost, eq 9, 11)
  double ise_deg2_s = 0.0;   // the same in deg²·s
  double iae_rad_s = 0.0;    // ∫ |e| dt over the error window
  double itae_rad_s2 = 0.0;  // ∫ t |e| dt over the error window (t from the run's start)
  double stimulation_charge_mC = 0.0;  // ∫ current_mA dt (mA·s = mC), whole run
  double motor_energy_J = 0.0;         // ∫ |τ_motor ω| dt, whole run (ω of the row, rad/s)
  double fes_duty_fraction = nan;      // share of rows with u_fes > 0 (NaN with no rows)
  double handover_window_s = 1.0;
  double max_abs_error_handover_deg = nan;  // NaN without a mode switch
  double max_abs_error_handover_t_s = nan;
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
  std::uint64_t fes_on_rows_ = 0;
  double last_switch_t_s_ = -std::numeric_limits<double>::infinity();
  // The previous row's integrands, added once the next row gives its dt.
  struct Held {
    double t_s = 0.0;
    double error_deg = 0.0;
    double current_mA = 0.0;
    double motor_power_W = 0.0;
  } held_{};
};

// The summary's scalar figures, in the order --summary-json writes them. This
// table is the one list of them: the JSON, the Python summary dict, knee_sweep's
// row (the figures with a sweep column) and the text summary (which names the
// figures it lays out, kSummaryTextLayout in run_metrics.cpp) all read it. A
// figure is a double, or a whole number (`whole`, e.g. rows).
struct SummaryFigure {
  std::string_view name;  // JSON key, Python key and sweep column name
  double RunSummary::*value = nullptr;
  std::uint64_t RunSummary::*whole = nullptr;
  int sweep_column = 0;  // its place among knee_sweep's figure columns (1 = first); 0 = not a sweep column
};
[[nodiscard]] std::span<const SummaryFigure> summary_figures() noexcept;
// The figures with a sweep column, in the sweep row's order.
[[nodiscard]] std::vector<SummaryFigure> sweep_figures();
// The figure's value as a double (a whole number converted).
[[nodiscard]] double figure_value(const SummaryFigure& figure, const RunSummary& summary) noexcept;
// Shortest round-trip text (std::to_chars), a whole number as its digits;
// `non_finite` for NaN and infinities.
[[nodiscard]] std::string figure_text(const SummaryFigure& figure, const RunSummary& summary,
                                      std::string_view non_finite);

// Human-readable, several lines, each ending in '\n'.
[[nodiscard]] std::string format_summary_text(const RunSummary& summary);
// One JSON object; NaN figures are null. `status` is added as "status".
[[nodiscard]] std::string format_summary_json(const RunSummary& summary, std::string_view status = "completed");

}  // namespace kneectl
