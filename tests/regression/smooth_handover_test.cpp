// config/smooth_handover.yaml (issue 12 item 2): the paper plant and PDT with
// controller.handover: blend and controller.feedforward. Over 0–100 s it must
// hold: max |e| after the 5 s ramp <= 1.0 deg (the paper controller: 6.6),
// RMS error <= 0.5 deg (0.89), mu after 30 s >= 0.93 (0.937), and ticks with
// stimulation (u > 0) >= 90 % of the paper run's. Thresholds from the issue;
// never loosen them. Both runs go through the loader and ClosedLoop, as
// knee_sim does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>

#include "config/config_loader.hpp"
#include "kneectl/closed_loop.hpp"

namespace kneectl {
namespace {

struct Figures {
  double max_error_after_ramp_deg = 0.0;
  double rms_error_deg = 0.0;
  double fatigue_min_from_30s = 1.0;
  std::uint64_t stimulated_ticks = 0;
  std::uint64_t mode_changes = 0;
  double charge_mA_s = 0.0;  // ∫ current dt
};

Figures run(const std::string& config) {
  const Scenario s = load_scenario(KNEECTL_SOURCE_DIR "/config/" + config);
  ClosedLoop<double> loop(s.loop);
  Figures f;
  double sum_sq = 0.0;
  std::uint64_t rows = 0;
  Mode last = Mode::fes;
  const double dt_s = 1.0 / s.loop.controller.rate_hz;
  const RunResult r = loop.run([&](const TickRecord<double>& rec) {
    const double e_deg = rec.command.error_rad * 180.0 / std::numbers::pi;
    sum_sq += e_deg * e_deg;
    ++rows;
    if (rec.t_s >= s.reference_settled_s()) f.max_error_after_ramp_deg = std::max(f.max_error_after_ramp_deg, std::abs(e_deg));
    if (rec.t_s >= 30.0) f.fatigue_min_from_30s = std::min(f.fatigue_min_from_30s, fatigue_of(rec.state));
    if (rec.command.u_fes > 0.0) ++f.stimulated_ticks;
    if (rec.tick > 0 && rec.command.mode != last) ++f.mode_changes;
    last = rec.command.mode;
    f.charge_mA_s += rec.command.current_mA * dt_s;
  });
  EXPECT_EQ(r.status, RunStatus::completed) << config;
  f.rms_error_deg = std::sqrt(sum_sq / static_cast<double>(rows));
  return f;
}

void print(const char* label, const Figures& f) {
  std::printf("%-7s max|e| after ramp %.3f deg, RMS %.3f deg, mu min after 30 s %.4f, stimulated ticks %llu, "
              "charge %.1f mA s, mode changes %llu\n",
              label, f.max_error_after_ramp_deg, f.rms_error_deg, f.fatigue_min_from_30s,
              static_cast<unsigned long long>(f.stimulated_ticks), f.charge_mA_s,
              static_cast<unsigned long long>(f.mode_changes));
}

// The issue-12 figures of a smooth hand-over against the paper's run: the
// error after the ramp within max_error_after_ramp_deg, RMS within 0.5°, the
// muscle kept fresh (μ >= 0.93 from 30 s), at least 90 % of the paper's
// stimulation, and the same switches (the PDT rule still decides them).
void expect_smooth(const Figures& f, const Figures& paper, double max_error_after_ramp_deg) {
  EXPECT_LE(f.max_error_after_ramp_deg, max_error_after_ramp_deg);
  EXPECT_LE(f.rms_error_deg, 0.5);
  EXPECT_GE(f.fatigue_min_from_30s, 0.93);
  EXPECT_GE(static_cast<double>(f.stimulated_ticks), 0.9 * static_cast<double>(paper.stimulated_ticks));
  EXPECT_EQ(f.mode_changes, paper.mode_changes);
}

TEST(SmoothHandover, HoldsTheIssue12Figures) {
  const Figures paper = run("paper.yaml");
  const Figures smooth = run("smooth_handover.yaml");
  ASSERT_NEAR(paper.max_error_after_ramp_deg, 6.6, 0.05);  // the baseline these thresholds were set against
  expect_smooth(smooth, paper, 1.0);
  print("paper:", paper);
  print("smooth:", smooth);
}

// config/smooth_tuned.yaml: smooth_handover.yaml with the FES gains that
// knee_tune finds for ITAE in the hybrid run (docs/tuning.md). It holds the
// issue's stretch target, max |e| <= 0.5 deg after the ramp (the paper's own
// figure for its switches), and the four figures above.
TEST(SmoothHandover, TunedConfigHoldsTheStretchTarget) {
  const Figures paper = run("paper.yaml");
  const Figures tuned = run("smooth_tuned.yaml");
  expect_smooth(tuned, paper, 0.5);
  print("tuned:", tuned);
}

}  // namespace
}  // namespace kneectl
