#include "sim/run_metrics.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "config/text_format.hpp"

namespace kneectl {

const char* direction_name(const ModeSwitch& s) noexcept {
  return s.to == Mode::motor ? "FES->motor" : "motor->FES";
}

RunMetrics::RunMetrics(const MetricsOptions& options) : options_(options) {
  s_.ramp_end_s = options.ramp_end_s;
  s_.fatigue_window_start_s = options.fatigue_window_start_s;
  s_.error_window_start_s = options.error_window_start_s;
  s_.error_window_end_s = options.error_window_end_s;
  s_.handover_window_s = options.handover_window_s;
}

void RunMetrics::add(const TickRecord<double>& record) {
  add(make_csv_row(record), record.tick, (record.command.status & status::mode_changed) != 0);
}

void RunMetrics::add(const CsvRow& row, std::uint64_t tick, bool mode_changed) {
  constexpr double rad_per_deg = 3.14159265358979323846 / 180.0;
  if (s_.rows > 0) {
    const double dt_s = row.t_s - held_.t_s;
    if (held_.t_s >= options_.error_window_start_s && held_.t_s < options_.error_window_end_s) {
      const double e = held_.error_deg * rad_per_deg;
      s_.ise_rad2_s += e * e * dt_s;
      s_.ise_deg2_s += held_.error_deg * held_.error_deg * dt_s;
      s_.iae_rad_s += std::abs(e) * dt_s;
      s_.itae_rad_s2 += held_.t_s * std::abs(e) * dt_s;
    }
    s_.stimulation_charge_mC += held_.current_mA * dt_s;
    s_.motor_energy_J += held_.motor_power_W * dt_s;
  }
  held_.t_s = row.t_s;
  held_.error_deg = row.error_deg;
  held_.current_mA = row.current_mA;
  held_.motor_power_W = std::abs(row.tau_motor_Nm * row.omega_deg_s * rad_per_deg);
  if (row.u_fes > 0.0) ++fes_on_rows_;

  const double abs_error = std::abs(row.error_deg);
  sum_sq_error_ += row.error_deg * row.error_deg;
  if (s_.rows == 0 || abs_error > s_.max_abs_error_deg) {
    s_.max_abs_error_deg = abs_error;
    s_.max_abs_error_t_s = row.t_s;
  }
  if (row.t_s >= options_.ramp_end_s &&
      (std::isnan(s_.max_abs_error_after_ramp_deg) || abs_error > s_.max_abs_error_after_ramp_deg)) {
    s_.max_abs_error_after_ramp_deg = abs_error;
    s_.max_abs_error_after_ramp_t_s = row.t_s;
  }
  if (row.t_s >= options_.fatigue_window_start_s) {
    if (std::isnan(s_.fatigue_min_in_window) || row.fatigue < s_.fatigue_min_in_window)
      s_.fatigue_min_in_window = row.fatigue;
    if (std::isnan(s_.fatigue_max_in_window) || row.fatigue > s_.fatigue_max_in_window)
      s_.fatigue_max_in_window = row.fatigue;
  }
  // The controller flags the tick that changed mode; a row fed without the
  // flag still counts when its mode differs from the previous row's.
  if (mode_changed || (previous_mode_ != 0 && row.mode != previous_mode_)) {
    const Mode to = row.mode == static_cast<int>(Mode::motor) ? Mode::motor : Mode::fes;
    s_.switches.push_back({tick, row.t_s, to == Mode::motor ? Mode::fes : Mode::motor, to});
    last_switch_t_s_ = row.t_s;
  }
  if (row.t_s - last_switch_t_s_ < options_.handover_window_s &&
      (std::isnan(s_.max_abs_error_handover_deg) || abs_error > s_.max_abs_error_handover_deg)) {
    s_.max_abs_error_handover_deg = abs_error;
    s_.max_abs_error_handover_t_s = row.t_s;
  }
  previous_mode_ = row.mode;
  s_.fatigue_end = row.fatigue;
  s_.t_end_s = row.t_s;
  ++s_.rows;
}

RunSummary RunMetrics::summary() const {
  RunSummary out = s_;
  if (out.rows > 0) {
    out.rms_error_deg = std::sqrt(sum_sq_error_ / static_cast<double>(out.rows));
    out.fes_duty_fraction = static_cast<double>(fes_on_rows_) / static_cast<double>(out.rows);
  }
  return out;
}

namespace {

using S = RunSummary;
constexpr SummaryFigure figure(std::string_view name, double S::*value, int sweep_column = 0) {
  return {name, value, nullptr, sweep_column};
}
// clang-format off
constexpr std::array kFigures{
    SummaryFigure{"rows", nullptr, &S::rows, 1},
    figure("t_end_s", &S::t_end_s),
    figure("rms_error_deg", &S::rms_error_deg, 2),
    figure("max_abs_error_deg", &S::max_abs_error_deg, 3),
    figure("max_abs_error_t_s", &S::max_abs_error_t_s),
    figure("ramp_end_s", &S::ramp_end_s),
    figure("max_abs_error_after_ramp_deg", &S::max_abs_error_after_ramp_deg, 4),
    figure("max_abs_error_after_ramp_t_s", &S::max_abs_error_after_ramp_t_s),
    figure("fatigue_window_start_s", &S::fatigue_window_start_s),
    figure("fatigue_min_in_window", &S::fatigue_min_in_window, 8),
    figure("fatigue_max_in_window", &S::fatigue_max_in_window, 9),
    figure("fatigue_end", &S::fatigue_end, 10),
    figure("error_window_start_s", &S::error_window_start_s),
    figure("error_window_end_s", &S::error_window_end_s),  // infinite (null): to the end
    figure("ise_rad2_s", &S::ise_rad2_s, 5),
    figure("ise_deg2_s", &S::ise_deg2_s),
    figure("iae_rad_s", &S::iae_rad_s, 6),
    figure("itae_rad_s2", &S::itae_rad_s2, 7),
    figure("stimulation_charge_mC", &S::stimulation_charge_mC, 11),
    figure("motor_energy_J", &S::motor_energy_J, 12),
    figure("fes_duty_fraction", &S::fes_duty_fraction, 13),
    figure("handover_window_s", &S::handover_window_s),
    figure("max_abs_error_handover_deg", &S::max_abs_error_handover_deg, 14),
    figure("max_abs_error_handover_t_s", &S::max_abs_error_handover_t_s),
};
// clang-format on

// The text summary's layout: "{name}" is a figure in shortest form,
// "{name:D}" with D fixed decimals ("n/a" for NaN). A line with a tab is a
// "label<TAB>value" row: indented, the label padded so the values line up.
// The mode switches follow, one line each.
constexpr std::string_view kSummaryTextLayout =
    "knee_sim summary: {rows} rows, t = 0 .. {t_end_s} s\n"
    "RMS error\t{rms_error_deg:4} deg\n"
    "max |error|\t{max_abs_error_deg:4} deg at t = {max_abs_error_t_s:2} s\n"
    "max |error| for t >= {ramp_end_s:2} s\t{max_abs_error_after_ramp_deg:4} deg at t = "
    "{max_abs_error_after_ramp_t_s:2} s\n"
    "fatigue for t >= {fatigue_window_start_s:0} s\tmin {fatigue_min_in_window:4}, max {fatigue_max_in_window:4}\n"
    "fatigue at the end\t{fatigue_end:4}\n"
    "ISE\t{ise_rad2_s:6} rad^2 s ({ise_deg2_s:3} deg^2 s)\n"
    "IAE\t{iae_rad_s:6} rad s\n"
    "stimulation charge\t{stimulation_charge_mC:3} mC\n"
    "motor energy\t{motor_energy_J:4} J\n"
    "FES duty\t{fes_duty_fraction:4} of the ticks\n"
    "max |error| at hand-overs\t{max_abs_error_handover_deg:4} deg at t = {max_abs_error_handover_t_s:2} s "
    "({handover_window_s:2} s after each switch)\n";

// JSON numbers: shortest round-trip text, null for NaN and infinities.
std::string number(double v) { return std::isfinite(v) ? shortest_text(v) : "null"; }

// Fixed decimals for the text summary.
std::string fixed(double v, int decimals) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  return std::string(buf, r.ptr);
}

const SummaryFigure& figure_named(std::string_view name) {
  for (const SummaryFigure& f : kFigures)
    if (f.name == name) return f;
  throw std::logic_error("run_metrics: no summary figure \"" + std::string(name) + "\"");
}

// One layout line with its placeholders filled in.
std::string fill(std::string_view text, const RunSummary& s) {
  std::string out;
  while (!text.empty()) {
    const std::size_t open = text.find('{');
    out += text.substr(0, open);
    if (open == std::string_view::npos) break;
    const std::size_t close = text.find('}', open);
    const std::string_view field = text.substr(open + 1, close - open - 1);
    const std::size_t colon = field.find(':');
    const SummaryFigure& f = figure_named(field.substr(0, colon));
    out += colon == std::string_view::npos
               ? figure_text(f, s, "null")
               : fixed(figure_value(f, s), std::stoi(std::string(field.substr(colon + 1))));
    text.remove_prefix(close + 1);
  }
  return out;
}

}  // namespace

std::span<const SummaryFigure> summary_figures() noexcept { return kFigures; }

std::vector<SummaryFigure> sweep_figures() {
  std::vector<SummaryFigure> out;
  for (const SummaryFigure& f : kFigures)
    if (f.sweep_column > 0) out.push_back(f);
  std::sort(out.begin(), out.end(),
            [](const SummaryFigure& a, const SummaryFigure& b) { return a.sweep_column < b.sweep_column; });
  return out;
}

double figure_value(const SummaryFigure& f, const RunSummary& s) noexcept {
  return f.whole != nullptr ? static_cast<double>(s.*f.whole) : s.*f.value;
}

std::string figure_text(const SummaryFigure& f, const RunSummary& s, std::string_view non_finite) {
  if (f.whole != nullptr) return std::to_string(s.*f.whole);
  const double v = s.*f.value;
  return std::isfinite(v) ? number(v) : std::string(non_finite);
}

std::string format_summary_text(const RunSummary& s) {
  constexpr std::size_t width = 30;  // labels padded to one column so the figures line up
  std::string out;
  std::string_view layout = kSummaryTextLayout;
  while (!layout.empty()) {
    const std::size_t end = layout.find('\n');
    const std::string_view line = layout.substr(0, end);
    layout.remove_prefix(end + 1);
    const std::size_t tab = line.find('\t');
    if (tab == std::string_view::npos) {
      out += fill(line, s) + "\n";
      continue;
    }
    std::string label = fill(line.substr(0, tab), s);
    if (label.size() < width) label.resize(width, ' ');
    out += "  " + label + fill(line.substr(tab + 1), s) + "\n";
  }
  std::string count = "mode switches";
  count.resize(width, ' ');
  out += "  " + count + std::to_string(s.switches.size()) + "\n";
  for (const ModeSwitch& m : s.switches)
    out += "    tick " + std::to_string(m.tick) + "  t = " + fixed(m.t_s, 2) + " s  " + direction_name(m) + "\n";
  return out;
}

std::string format_summary_json(const RunSummary& s, std::string_view status) {
  std::string out = "{\n";
  out += "  \"status\": \"" + std::string(status) + "\",\n";
  for (const SummaryFigure& f : kFigures)
    out += "  \"" + std::string(f.name) + "\": " + figure_text(f, s, "null") + ",\n";
  out += "  \"mode_switches\": [";
  for (std::size_t i = 0; i < s.switches.size(); ++i) {
    const ModeSwitch& m = s.switches[i];
    out += std::string(i == 0 ? "\n" : ",\n") + "    {\"tick\": " + std::to_string(m.tick) +
           ", \"t_s\": " + number(m.t_s) + ", \"from_mode\": " + std::to_string(static_cast<int>(m.from)) +
           ", \"to_mode\": " + std::to_string(static_cast<int>(m.to)) + ", \"direction\": \"" +
           direction_name(m) + "\"}";
  }
  out += s.switches.empty() ? "]\n" : "\n  ]\n";
  out += "}\n";
  return out;
}

}  // namespace kneectl
