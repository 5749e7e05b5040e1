// The fatigue estimator's targets (issue 15 item 4) over the paper scenario,
// in-process through the loader and ClosedLoop as knee_sim runs it:
//   - nominal patient (plant = model): max |μ − μ̂| <= 1e-4 over the whole run;
//   - a patient who tires faster (T_f 18 s, T_r 70 s) and is 20 % weaker
//     (c0..c2 x 0.8), model nominal: max |μ − μ̂| <= 0.015 after 10 s;
//   - the same with faults.sensor.noise_deg = 0.1: <= 0.03 after 10 s;
//   - the strength estimate after 10 s of stimulation within 2 % of 0.8.
// Thresholds from the issue; never loosen them. The test also prints the
// true μ at every FES→motor switch for the observer and the estimator
// (against μ_th), which the issue asks to report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/fault_injection.hpp"
#include "sim/run_scenario.hpp"
#include "kneectl/closed_loop.hpp"

namespace kneectl {
namespace {

constexpr double kWeaker = 0.8;  // the patient's c0..c2 over the model's

// The patient of the issue; the controller's model stays the paper's.
std::vector<Override> tired_weaker_patient() {
  const PlantParams<double> paper{};
  const auto text = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  return {
      {"plant.muscle.fatigue_tau_s", "18"},
      {"plant.muscle.recovery_tau_s", "70"},
      {"plant.muscle.c0", text(paper.muscle.c0 * kWeaker)},
      {"plant.muscle.c1", text(paper.muscle.c1 * kWeaker)},
      {"plant.muscle.c2", text(paper.muscle.c2 * kWeaker)},
      {"controller.model.muscle.fatigue_tau_s", text(paper.muscle.dynamics.fatigue_tau_s)},
      {"controller.model.muscle.recovery_tau_s", text(paper.muscle.dynamics.recovery_tau_s)},
      {"controller.model.muscle.c0", text(paper.muscle.c0)},
      {"controller.model.muscle.c1", text(paper.muscle.c1)},
      {"controller.model.muscle.c2", text(paper.muscle.c2)},
  };
}

struct Switch {
  double t_s, mu, mu_hat, std;
};

struct Figures {
  double max_gap = 0.0;          // max |μ − μ̂| over the run
  double max_gap_from_10s = 0.0;  // ... over t >= 10 s
  double worst_t_s = 0.0;         // where the latter is
  double strength_after_10s_stim = std::nan("");  // ŝ when 10 s of stimulation are done
  double max_strength_error_after = 0.0;          // max |ŝ/s − 1| from then on
  std::vector<Switch> switches;   // FES→motor
  double threshold = 0.0;
};

Figures run(std::vector<Override> overrides, const char* source, double true_strength) {
  overrides.push_back({"controller.fatigue_source", source});
  const Scenario s = load_scenario(KNEECTL_SOURCE_DIR "/config/paper.yaml", overrides);
  ClosedLoop<double> loop(s.loop);
  Figures f;
  f.threshold = s.loop.controller.scheduler.fatigue_threshold;
  const double dt_s = 1.0 / s.loop.controller.rate_hz;
  double stimulated_s = 0.0;
  Mode last = Mode::fes;
  const auto sink = [&](const TickRecord<double>& r) {
    const double mu = fatigue_of(r.state);
    const double gap = std::abs(mu - r.command.fatigue_estimate);
    f.max_gap = std::max(f.max_gap, gap);
    if (r.t_s >= 10.0 && !(gap <= f.max_gap_from_10s)) {
      f.max_gap_from_10s = gap;
      f.worst_t_s = r.t_s;
    }
    if (r.tick > 0 && last == Mode::fes && r.command.mode == Mode::motor)
      f.switches.push_back({r.t_s, mu, r.command.fatigue_estimate, r.command.fatigue_std});
    last = r.command.mode;
    // ŝ after this tick's correction (the sink runs after the tick).
    const double strength = loop.controller().strength_estimate();
    if (stimulated_s >= 10.0 - 1e-9) {
      if (std::isnan(f.strength_after_10s_stim)) f.strength_after_10s_stim = strength;
      f.max_strength_error_after = std::max(f.max_strength_error_after, std::abs(strength / true_strength - 1.0));
    }
    if (r.command.u_fes > 0.0) stimulated_s += dt_s;
  };
  // The fault path as knee_sim takes it (run_scenario.hpp).
  Rk4Stepper<double> rk4{s.loop.substeps};
  const RunResult result = with_fault_path(s, [&](auto& path) { return loop.run(rk4, sink, path); });
  EXPECT_EQ(result.status, RunStatus::completed);
  return f;
}

void print(const char* what, const Figures& f) {
  std::printf("%s: max|mu - mu_hat| %.3g (whole run), %.4f after 10 s (at %.2f s)", what, f.max_gap,
              f.max_gap_from_10s, f.worst_t_s);
  if (!std::isnan(f.strength_after_10s_stim))
    std::printf(", strength after 10 s of stimulation %.4f (max error after %.2f %%)", f.strength_after_10s_stim,
                100.0 * f.max_strength_error_after);
  std::printf("\n");
  for (const Switch& s : f.switches)
    std::printf("  FES->motor at %6.2f s: true mu %.4f (mu_th %.2f: %s), mu_hat %.4f, std %.4f\n", s.t_s, s.mu,
                f.threshold, s.mu >= f.threshold ? "above" : "below", s.mu_hat, s.std);
}

TEST(FatigueEstimator, NominalPatientIsTrackedWithin1e4) {
  const Figures f = run({}, "estimator", 1.0);
  print("nominal, estimator", f);
  EXPECT_LE(f.max_gap, 1e-4);
}

TEST(FatigueEstimator, TiredWeakerPatientWithin0015After10s) {
  const Figures observer = run(tired_weaker_patient(), "observer", kWeaker);
  const Figures estimator = run(tired_weaker_patient(), "estimator", kWeaker);
  print("tired + weaker, observer", observer);
  print("tired + weaker, estimator", estimator);
  EXPECT_LE(estimator.max_gap_from_10s, 0.015);
  EXPECT_GT(observer.max_gap_from_10s, 0.03);  // the problem the estimator answers is there
}

TEST(FatigueEstimator, TiredWeakerPatientWithSensorNoiseWithin003After10s) {
  std::vector<Override> o = tired_weaker_patient();
  o.push_back({"faults.sensor.noise_deg", "0.1"});
  const Figures observer = run(o, "observer", kWeaker);
  const Figures estimator = run(o, "estimator", kWeaker);
  print("tired + weaker, noise 0.1 deg, observer", observer);
  print("tired + weaker, noise 0.1 deg, estimator", estimator);
  EXPECT_LE(estimator.max_gap_from_10s, 0.03);
}

TEST(FatigueEstimator, StrengthWithin2PercentAfter10sOfStimulation) {
  const Figures f = run(tired_weaker_patient(), "estimator", kWeaker);
  ASSERT_FALSE(std::isnan(f.strength_after_10s_stim));
  EXPECT_NEAR(f.strength_after_10s_stim / kWeaker, 1.0, 0.02);
}

}  // namespace
}  // namespace kneectl
