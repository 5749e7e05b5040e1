// RunMetrics and the CSV row on hand-made records.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "sim/csv_writer.hpp"
#include "sim/run_metrics.hpp"

namespace {

kneectl::CsvRow row(double t_s, double ref_deg, double theta_deg, double fatigue, int mode) {
  kneectl::CsvRow r{};
  r.t_s = t_s;
  r.ref_deg = ref_deg;
  r.theta_deg = theta_deg;
  r.error_deg = ref_deg - theta_deg;
  r.fatigue = fatigue;
  r.mode = mode;
  return r;
}

TEST(RunMetrics, FiguresOverHandMadeRows) {
  kneectl::RunMetrics m({/*ramp_end_s=*/1.0, /*fatigue_window_start_s=*/2.0});
  m.add(row(0.0, 0.0, 0.0, 1.0, 2), 0, false);   // error 0
  m.add(row(1.0, 3.0, 0.0, 0.99, 2), 1, false);  // error 3 (first row at ramp end)
  m.add(row(2.0, 3.0, 7.0, 0.97, 1), 2, true);   // error −4, FES→motor
  m.add(row(3.0, 3.0, 3.0, 0.98, 2), 3, false);  // error 0, motor→FES by mode difference
  const kneectl::RunSummary s = m.summary();
  EXPECT_EQ(s.rows, 4u);
  EXPECT_DOUBLE_EQ(s.rms_error_deg, std::sqrt((9.0 + 16.0) / 4.0));
  EXPECT_EQ(s.max_abs_error_deg, 4.0);
  EXPECT_EQ(s.max_abs_error_t_s, 2.0);
  EXPECT_EQ(s.max_abs_error_after_ramp_deg, 4.0);
  EXPECT_EQ(s.fatigue_min_in_window, 0.97);
  EXPECT_EQ(s.fatigue_max_in_window, 0.98);
  EXPECT_EQ(s.fatigue_end, 0.98);
  ASSERT_EQ(s.switches.size(), 2u);
  EXPECT_EQ(s.switches[0].tick, 2u);
  EXPECT_EQ(s.switches[0].to, kneectl::Mode::motor);
  EXPECT_STREQ(kneectl::direction_name(s.switches[0]), "FES->motor");
  EXPECT_EQ(s.switches[1].tick, 3u);
  EXPECT_EQ(s.switches[1].to, kneectl::Mode::fes);
}

// A synthetic run with known integrals: 5 rows 0.1 s apart, each row's value
// held for the 0.1 s up to the next row (the last row adds nothing).
kneectl::CsvRow energy_row(double t_s, double error_deg, double current_mA, double u_fes, double tau_Nm,
                           double omega_deg_s) {
  kneectl::CsvRow r = row(t_s, error_deg, 0.0, 1.0, 2);
  r.current_mA = current_mA;
  r.u_fes = u_fes;
  r.tau_motor_Nm = tau_Nm;
  r.omega_deg_s = omega_deg_s;
  return r;
}

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

void add_synthetic_run(kneectl::RunMetrics& m) {
  //                      t     e°    mA    u     τ      ω°/s
  m.add(energy_row(0.0, 2.0, 20.0, 0.1, 0.0, 0.0), 0, false);
  m.add(energy_row(0.1, -4.0, 30.0, 0.3, 0.0, 0.0), 1, false);
  m.add(energy_row(0.2, 0.0, 0.0, 0.0, 10.0, 90.0), 2, false);
  m.add(energy_row(0.3, 6.0, 0.0, 0.0, -5.0, 180.0), 3, false);
  m.add(energy_row(0.4, 100.0, 50.0, 0.5, 99.0, 99.0), 4, false);  // last: counted in duty, not in integrals
}

TEST(RunMetrics, IntegralsOfASyntheticRun) {
  kneectl::RunMetrics m({0.0, 30.0});
  add_synthetic_run(m);
  const kneectl::RunSummary s = m.summary();
  // Each sum is over rows 0..3 times their 0.1 s (t differences, so not exactly 0.1).
  const double dt[4] = {0.1 - 0.0, 0.2 - 0.1, 0.3 - 0.2, 0.4 - 0.3};
  const double e_deg[4] = {2.0, -4.0, 0.0, 6.0};
  double ise_deg = 0.0, ise_rad = 0.0, iae = 0.0, itae = 0.0;
  const double t[4] = {0.0, 0.1, 0.2, 0.3};
  for (int i = 0; i < 4; ++i) {
    ise_deg += e_deg[i] * e_deg[i] * dt[i];
    ise_rad += (e_deg[i] * kRadPerDeg) * (e_deg[i] * kRadPerDeg) * dt[i];
    iae += std::abs(e_deg[i] * kRadPerDeg) * dt[i];
    itae += t[i] * std::abs(e_deg[i] * kRadPerDeg) * dt[i];
  }
  EXPECT_NEAR(ise_deg, 5.6, 1e-12);  // (4 + 16 + 0 + 36) · 0.1
  EXPECT_DOUBLE_EQ(s.ise_deg2_s, ise_deg);
  EXPECT_DOUBLE_EQ(s.ise_rad2_s, ise_rad);
  EXPECT_NEAR(s.ise_rad2_s, 5.6 * kRadPerDeg * kRadPerDeg, 1e-15);
  EXPECT_NEAR(s.iae_rad_s, 1.2 * kRadPerDeg, 1e-15);  // (2 + 4 + 0 + 6) · 0.1
  EXPECT_DOUBLE_EQ(s.iae_rad_s, iae);
  EXPECT_NEAR(s.itae_rad_s2, (0.1 * 4 + 0.3 * 6) * 0.1 * kRadPerDeg, 1e-15);  // 0.22 deg s²
  EXPECT_DOUBLE_EQ(s.itae_rad_s2, itae);
  EXPECT_NEAR(s.stimulation_charge_mC, 5.0, 1e-12);  // (20 + 30) mA · 0.1 s
  // |10 N·m · π/2 rad/s| · 0.1 s + |−5 N·m · π rad/s| · 0.1 s = π J
  EXPECT_NEAR(s.motor_energy_J, 3.14159265358979323846, 1e-12);
  EXPECT_DOUBLE_EQ(s.fes_duty_fraction, 3.0 / 5.0);  // rows 0, 1 and 4 stimulate

  const std::string json = kneectl::format_summary_json(s, "completed");
  for (const char* key : {"\"ise_rad2_s\": ", "\"ise_deg2_s\": ", "\"iae_rad_s\": ", "\"itae_rad_s2\": ",
                          "\"stimulation_charge_mC\": ", "\"motor_energy_J\": ", "\"fes_duty_fraction\": 0.6,",
                          "\"error_window_start_s\": 0,", "\"error_window_end_s\": null,"})
    EXPECT_NE(json.find(key), std::string::npos) << key << "\n" << json;
}

TEST(RunMetrics, ErrorIntegralsOverAWindow) {
  kneectl::MetricsOptions options{};
  options.error_window_start_s = 0.1;
  options.error_window_end_s = 0.3;  // rows at t = 0.1 and 0.2 only
  kneectl::RunMetrics m(options);
  add_synthetic_run(m);
  const kneectl::RunSummary s = m.summary();
  EXPECT_NEAR(s.ise_deg2_s, 16.0 * 0.1, 1e-12);
  EXPECT_NEAR(s.iae_rad_s, 4.0 * 0.1 * kRadPerDeg, 1e-15);
  EXPECT_NEAR(s.itae_rad_s2, 0.1 * 4.0 * 0.1 * kRadPerDeg, 1e-15);
  // The charge, energy and duty are whole-run figures.
  EXPECT_NEAR(s.stimulation_charge_mC, 5.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.fes_duty_fraction, 0.6);
}

TEST(RunMetrics, OneRowHasNoIntegralsAndNoRowsNoDuty) {
  kneectl::RunMetrics none({0.0, 30.0});
  EXPECT_TRUE(std::isnan(none.summary().fes_duty_fraction));
  kneectl::RunMetrics one({0.0, 30.0});
  one.add(energy_row(0.0, 5.0, 40.0, 0.5, 3.0, 30.0), 0, false);
  const kneectl::RunSummary s = one.summary();
  EXPECT_EQ(s.ise_rad2_s, 0.0);
  EXPECT_EQ(s.stimulation_charge_mC, 0.0);
  EXPECT_EQ(s.motor_energy_J, 0.0);
  EXPECT_EQ(s.fes_duty_fraction, 1.0);
}

TEST(RunMetrics, HandOverErrorIsTheLargestWithinTheWindowAfterASwitch) {
  kneectl::MetricsOptions options{};
  options.handover_window_s = 1.0;
  kneectl::RunMetrics m(options);
  m.add(row(0.0, 0.0, 9.0, 1.0, 2), 0, false);   // error −9, before any switch: not counted
  m.add(row(1.0, 0.0, 2.0, 1.0, 1), 1, true);    // switch: error −2
  m.add(row(1.5, 0.0, -3.0, 1.0, 1), 2, false);  // 0.5 s after: error 3
  m.add(row(2.0, 0.0, 8.0, 1.0, 1), 3, false);   // 1 s after: outside
  m.add(row(3.0, 0.0, 1.0, 1.0, 2), 4, false);   // switch by mode difference: error −1
  kneectl::RunSummary s = m.summary();
  EXPECT_EQ(s.max_abs_error_handover_deg, 3.0);
  EXPECT_EQ(s.max_abs_error_handover_t_s, 1.5);
  const std::string json = kneectl::format_summary_json(s, "completed");
  EXPECT_NE(json.find("\"max_abs_error_handover_deg\": 3,"), std::string::npos) << json;

  kneectl::RunMetrics no_switch(options);
  no_switch.add(row(0.0, 0.0, 9.0, 1.0, 2), 0, false);
  EXPECT_TRUE(std::isnan(no_switch.summary().max_abs_error_handover_deg));
}

TEST(RunMetrics, EmptyWindowsAreNullInJson) {
  kneectl::RunMetrics m({0.0, 30.0});
  m.add(row(0.0, 1.0, 0.0, 1.0, 2), 0, false);
  const kneectl::RunSummary s = m.summary();
  EXPECT_TRUE(std::isnan(s.fatigue_min_in_window));
  const std::string json = kneectl::format_summary_json(s, "completed");
  EXPECT_NE(json.find("\"fatigue_min_in_window\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rms_error_deg\": 1,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"mode_switches\": []"), std::string::npos) << json;
}

TEST(CsvWriter, RowsRoundTripAndErrorIsRefMinusTheta) {
  kneectl::TickRecord<double> rec{};
  rec.tick = 7;
  rec.t_s = 0.07;
  rec.state = kneectl::make_plant_state(0.1, -0.2, 0.3, 0.9);
  rec.command.reference_rad = 1.0 / 3.0;
  rec.command.mode = kneectl::Mode::fes;
  rec.command.u_fes = 0.25;
  rec.command.current_mA = 28.575;
  rec.command.stage = 3;
  rec.command.status = kneectl::status::fault | kneectl::status::mode_changed;
  rec.command.fault = kneectl::FaultCause::emergency_stop;
  rec.torques = {1.5, -2.5, 3.5};
  const kneectl::CsvRow r = kneectl::make_csv_row(rec);
  EXPECT_EQ(r.error_deg, r.ref_deg - r.theta_deg);
  EXPECT_NEAR(r.theta_deg, 0.1 * 180.0 / 3.141592653589793, 1e-12);
  EXPECT_NEAR(r.fatigue, 0.9, 1e-15);
  EXPECT_EQ(r.tau_gravity_Nm, 1.5);
  EXPECT_EQ(r.tau_passive_Nm, -2.5);
  EXPECT_EQ(r.tau_fes_Nm, 3.5);

  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    kneectl::CsvWriter w(f, 16);  // tiny buffer: forces drains between rows
    w.write_header();
    w.write_row(r);
    w.write_row(r);
    EXPECT_TRUE(w.flush());
  }
  std::rewind(f);
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
  std::fclose(f);
  const std::string header(kneectl::kCsvHeader);
  ASSERT_EQ(text.substr(0, header.size() + 1), header + "\n");
  const std::string first = text.substr(header.size() + 1, text.find('\n', header.size() + 1) - header.size() - 1);
  EXPECT_EQ(first.substr(0, 5), "0.07,");
  // mode, stage, status bits 3|4, fault 1, fatigue_std 0, disturbance_estimate_Nm 0
  EXPECT_EQ(first.substr(first.size() - 13), ",2,3,24,1,0,0");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);
  // Every field reads back to the exact double written.
  double ref_back = 0.0;
  const std::size_t c1 = first.find(',') + 1;
  ref_back = std::stod(first.substr(c1, first.find(',', c1) - c1));
  EXPECT_EQ(ref_back, r.ref_deg);
}

}  // namespace

namespace {

// The columns are generated from one list (csv_writer.hpp): the header is
// still spec §7's line, and one name per column.
TEST(CsvColumns, HeaderIsTheSpecLineWithOneNamePerColumn) {
  EXPECT_EQ(kneectl::kCsvHeader,
            "t_s,ref_deg,theta_deg,error_deg,omega_deg_s,activation,fatigue,fatigue_estimate,u_fes,current_mA,"
            "tau_motor_Nm,tau_fes_Nm,tau_passive_Nm,tau_gravity_Nm,mode,stage,status,fault,fatigue_std,"
            "disturbance_estimate_Nm");
  EXPECT_EQ(static_cast<std::size_t>(std::count(kneectl::kCsvHeader.begin(), kneectl::kCsvHeader.end(), ',')) + 1,
            kneectl::kCsvColumnCount);
}

// Every figure of the table is a JSON key, once, in the table's order, and
// the text layout names only figures of the table (it would throw).
TEST(SummaryFigures, JsonHoldsEveryFigureInTableOrder) {
  kneectl::RunMetrics m;
  m.add(row(0.0, 1.0, 0.5, 1.0, 2), 0, false);
  m.add(row(0.01, 1.0, 0.75, 0.99, 1), 1, true);
  const kneectl::RunSummary s = m.summary();
  const std::string json = kneectl::format_summary_json(s);
  std::size_t previous = 0;
  for (const kneectl::SummaryFigure& f : kneectl::summary_figures()) {
    const std::string key = "\"" + std::string(f.name) + "\": ";
    const std::size_t at = json.find(key);
    ASSERT_NE(at, std::string::npos) << f.name;
    EXPECT_EQ(json.find(key, at + 1), std::string::npos) << f.name;
    EXPECT_GT(at, previous) << f.name;
    previous = at;
    EXPECT_EQ(json.substr(at + key.size(), json.find(',', at) - at - key.size()), kneectl::figure_text(f, s, "null"))
        << f.name;
  }
  EXPECT_NO_THROW(static_cast<void>(kneectl::format_summary_text(s)));
}

}  // namespace
