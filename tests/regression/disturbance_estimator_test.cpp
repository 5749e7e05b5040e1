// The fatigue estimator under an unmodelled joint torque (issue 24), on
// config/tired_patient.yaml as knee_sim runs it (loader + ClosedLoop), with
// --set faults.disturbance.torque_Nm=D --set faults.disturbance.from_s=20:
//   - with the disturbance state (the file's disturbance_noise 0.14):
//     2 N·m → max |μ − μ̂| after 30 s <= 0.02; ±5 N·m → <= 0.06;
//   - without it (the density 0) the same runs are far off (the problem);
//   - with the state and no disturbance the issue-15 targets still hold
//     (nominal <= 1e-4, tired <= 0.015 and with 0.1° noise <= 0.03 after
//     10 s, strength within 2 %);
//   - σ_μ grows while μ and d cannot be told apart (FES after the onset),
//     and the motor phases, where d alone acts, shrink σ_d.
// Thresholds from the issue; never loosen them. The table is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "kneectl/closed_loop.hpp"
#include "sim/fault_injection.hpp"
#include "sim/run_scenario.hpp"

namespace kneectl {
namespace {

constexpr double kWeaker = 0.8;       // tired_patient.yaml's c0..c2 over the model's
constexpr double kOnset_s = 20.0;     // the disturbance's start
constexpr double kSettled_s = 30.0;   // the issue's "after 30 s"

struct Stretch {  // one FES stretch: σ_μ at its first and last tick, its peak
  double from_s, to_s, std_first, std_last, std_peak;
};

struct Figures {
  double max_gap_from_10s = 0.0;
  double max_gap_from_30s = 0.0;
  double worst_t_s = 0.0;  // of the latter
  double max_gap = 0.0;    // whole run
  double strength_after_10s_stim = std::nan("");
  double disturbance_end_Nm = std::nan("");
  std::vector<Stretch> fes_after_onset;
  std::vector<double> motor_dd_first, motor_dd_last;  // σ_d² at each motor stretch's ends (after the onset)
  std::vector<double> motor_from_s, motor_to_s;
};

std::string text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

Figures run(const char* config, std::vector<Override> overrides) {
  const Scenario s = load_scenario(std::string(KNEECTL_SOURCE_DIR "/config/") + config, overrides);
  ClosedLoop<double> loop(s.loop);
  Figures f;
  const double dt_s = 1.0 / s.loop.controller.rate_hz;
  double stimulated_s = 0.0;
  Mode last = Mode::motor;
  const auto sink = [&](const TickRecord<double>& r) {
    const double mu = fatigue_of(r.state);
    const double gap = std::abs(mu - r.command.fatigue_estimate);
    f.max_gap = std::max(f.max_gap, gap);
    if (r.t_s >= 10.0) f.max_gap_from_10s = std::max(f.max_gap_from_10s, gap);
    if (r.t_s >= kSettled_s && !(gap <= f.max_gap_from_30s)) {
      f.max_gap_from_30s = gap;
      f.worst_t_s = r.t_s;
    }
    const double sd = r.command.fatigue_std;
    const double p_dd = loop.controller().state().estimator.p_dd;
    if (r.t_s >= kOnset_s) {
      const bool starts = r.command.mode != last;
      if (r.command.mode == Mode::fes) {
        if (starts || f.fes_after_onset.empty()) f.fes_after_onset.push_back({r.t_s, r.t_s, sd, sd, sd});
        Stretch& st = f.fes_after_onset.back();
        st.to_s = r.t_s;
        st.std_last = sd;
        st.std_peak = std::max(st.std_peak, sd);
      } else {
        if (starts || f.motor_dd_first.empty()) {
          f.motor_dd_first.push_back(p_dd);
          f.motor_dd_last.push_back(p_dd);
          f.motor_from_s.push_back(r.t_s);
          f.motor_to_s.push_back(r.t_s);
        }
        f.motor_dd_last.back() = p_dd;
        f.motor_to_s.back() = r.t_s;
      }
    }
    last = r.command.mode;
    if (stimulated_s >= 10.0 - 1e-9 && std::isnan(f.strength_after_10s_stim))
      f.strength_after_10s_stim = loop.controller().strength_estimate();
    if (r.command.u_fes > 0.0) stimulated_s += dt_s;
    f.disturbance_end_Nm = r.command.disturbance_estimate_Nm;
  };
  // The fault path as knee_sim takes it (run_scenario.hpp).
  Rk4Stepper<double> rk4{s.loop.substeps};
  const RunResult result = with_fault_path(s, [&](auto& path) { return loop.run(rk4, sink, path); });
  EXPECT_EQ(result.status, RunStatus::completed);
  return f;
}

std::vector<Override> disturbance(double torque_Nm, bool with_state) {
  std::vector<Override> o{{"faults.disturbance.torque_Nm", text(torque_Nm)},
                          {"faults.disturbance.from_s", text(kOnset_s)}};
  if (!with_state) o.push_back({"controller.estimator.disturbance_noise_Nm_per_sqrt_s", "0"});
  return o;
}

TEST(DisturbanceEstimator, TiredPatientTableUnderATorqueDisturbance) {
  struct Row {
    double torque_Nm, target;
  };
  const Row rows[] = {{0.0, 0.015}, {2.0, 0.02}, {5.0, 0.06}, {-5.0, 0.06}};
  std::printf("config/tired_patient.yaml, disturbance from %.0f s: max |mu - mu_hat| after %.0f s\n", kOnset_s,
              kSettled_s);
  std::printf("  D (N m) | without d state | with d state (at t)   | target | d_hat at 100 s\n");
  for (const Row& row : rows) {
    const Figures off = run("tired_patient.yaml", disturbance(row.torque_Nm, false));
    const Figures on = run("tired_patient.yaml", disturbance(row.torque_Nm, true));
    std::printf("  %7.1f | %15.4f | %8.4f (%6.2f s)     | %6.3f | %.3f\n", row.torque_Nm, off.max_gap_from_30s,
                on.max_gap_from_30s, on.worst_t_s, row.target, on.disturbance_end_Nm);
    EXPECT_LE(on.max_gap_from_30s, row.target) << "D = " << row.torque_Nm;
    if (row.torque_Nm != 0.0) {
      EXPECT_GT(off.max_gap_from_30s, 0.06) << "the problem the state answers is there, D = " << row.torque_Nm;
      EXPECT_NEAR(on.disturbance_end_Nm, row.torque_Nm, 0.1 * std::abs(row.torque_Nm));
    }
  }
}

TEST(DisturbanceEstimator, Issue15TargetsHoldWithTheDisturbanceState) {
  // Tired + weaker (the file as is) and the same with 0.1° of sensor noise.
  const Figures tired = run("tired_patient.yaml", {});
  std::vector<Override> noisy{{"faults.sensor.noise_deg", "0.1"}};
  const Figures noise = run("tired_patient.yaml", noisy);
  std::printf("with the d state: tired %.4f, noise 0.1 deg %.4f after 10 s; strength after 10 s of FES %.4f\n",
              tired.max_gap_from_10s, noise.max_gap_from_10s, tired.strength_after_10s_stim);
  EXPECT_LE(tired.max_gap_from_10s, 0.015);
  EXPECT_LE(noise.max_gap_from_10s, 0.03);
  ASSERT_FALSE(std::isnan(tired.strength_after_10s_stim));
  EXPECT_NEAR(tired.strength_after_10s_stim / kWeaker, 1.0, 0.02);
  // The nominal patient (plant = model) with the state on.
  const Figures nominal = run("paper.yaml", {{"controller.fatigue_source", "estimator"},
                                             {"controller.estimator.disturbance_noise_Nm_per_sqrt_s", "0.14"}});
  std::printf("with the d state: nominal patient max |mu - mu_hat| %.3g (whole run)\n", nominal.max_gap);
  EXPECT_LE(nominal.max_gap, 1e-4);
}

TEST(DisturbanceEstimator, FatigueStdGrowsWhileFatigueAndDisturbanceAreConfounded) {
  const Figures on = run("tired_patient.yaml", disturbance(2.0, true));
  const Figures off = run("tired_patient.yaml", disturbance(2.0, false));
  ASSERT_FALSE(on.fes_after_onset.empty());
  ASSERT_FALSE(off.fes_after_onset.empty());
  double peak_on = 0.0, peak_off = 0.0;
  for (const Stretch& st : on.fes_after_onset) {
    std::printf("  with d: FES %6.2f..%6.2f s: sigma_mu %.4f -> %.4f (peak %.4f)\n", st.from_s, st.to_s,
                st.std_first, st.std_last, st.std_peak);
    // While stimulating, μ and d act on the same torque balance: σ_μ rises.
    if (st.to_s - st.from_s >= 1.0) {
      EXPECT_GT(st.std_last, st.std_first) << "FES from " << st.from_s << " s";
    }
    peak_on = std::max(peak_on, st.std_peak);
  }
  for (const Stretch& st : off.fes_after_onset) peak_off = std::max(peak_off, st.std_peak);
  std::printf("  peak sigma_mu in FES after the onset: %.4f with d, %.4f without\n", peak_on, peak_off);
  EXPECT_GT(peak_on, peak_off);
  // In the motor phases α → 0, so θ sees d alone: its variance falls.
  ASSERT_FALSE(on.motor_dd_first.empty());
  for (std::size_t i = 0; i < on.motor_dd_first.size(); ++i) {
    std::printf("  with d: motor %6.2f..%6.2f s: sigma_d %.4f -> %.4f N m\n", on.motor_from_s[i], on.motor_to_s[i],
                std::sqrt(on.motor_dd_first[i]), std::sqrt(on.motor_dd_last[i]));
    if (on.motor_to_s[i] - on.motor_from_s[i] >= 1.0) {  // not the run's last tick
      EXPECT_LT(on.motor_dd_last[i], on.motor_dd_first[i]) << "motor from " << on.motor_from_s[i] << " s";
    }
  }
}

}  // namespace
}  // namespace kneectl
