// rk4 (the fixed-step loop) against cvode (the reference), spec §6.
//
// 1. Paper scenario with the defaults of both (rk4: 10 substeps; cvode:
//    rtol 1e-10 / atol 1e-12): θ within 1e-6 rad, μ within 1e-7, and the
//    same mode on every tick.
// 2. Order of convergence: rk4's max θ error against cvode must fall by
//    16 ± 3 per halving of the step (substeps 1, 2, 4, 8), in the closed loop
//    and, as a check free of the controller, on a fixed command sequence.
//
// The reference for (2) is tightened to rtol 1e-14 / atol 1e-16. With the
// default 1e-10 / 1e-12 CVODE's own global error on θ over the paper scenario
// is ~6.5e-8 rad, above rk4's error at 8 substeps (~9e-10 rad), so the ratios
// would measure CVODE, not rk4. At 1e-14 / 1e-16 the reference differs from
// rk4 with 64 substeps (error ~2e-13) by a small fraction of rk4(8)'s error,
// which the test checks before trusting the ratios.
//
// The closed loop is not smooth everywhere: the scheduler's mode sequence is
// discrete and the FES output is clamped to [0, 1]. The clamp is Lipschitz,
// so it keeps the h⁴ error order; a mode flipping by one tick would not, so
// every run here must reproduce the reference's mode sequence tick by tick,
// otherwise the ratios would be meaningless and the test says so.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/cvode_stepper.hpp"
#include "run_recorder.hpp"

namespace {

using kneectl::CvodeStepper;
using kneectl_test::Trajectory;

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

template <typename F>
double seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

constexpr double reference_rtol = 1e-14;
constexpr double reference_atol = 1e-16;
constexpr std::array<std::uint32_t, 4> substep_ladder{1, 2, 4, 8};
constexpr double expected_ratio = 16.0;  // RK4: error ∝ h⁴, 2⁴ per halving
constexpr double ratio_band = 3.0;

TEST(CrossCheck, PaperScenarioRk4AgreesWithCvode) {
  const kneectl::ClosedLoopConfig<double> cfg{};  // the paper scenario
  ASSERT_EQ(cfg.substeps, 10u);
  kneectl::Rk4Stepper<double> rk4{cfg.substeps};
  CvodeStepper cvode;  // spec defaults
  Trajectory a;
  Trajectory b;
  const double rk4_s = seconds_of([&] { a = kneectl_test::record_run(cfg, rk4); });
  const double cvode_s = seconds_of([&] { b = kneectl_test::record_run(cfg, cvode); });
  ASSERT_EQ(a.result.status, kneectl::RunStatus::completed);
  ASSERT_EQ(b.result.status, kneectl::RunStatus::completed) << cvode.error_message();
  ASSERT_EQ(a.theta_rad.size(), 10001u);
  ASSERT_EQ(b.theta_rad.size(), 10001u);

  const double d_theta = max_abs_diff(a.theta_rad, b.theta_rad);
  const double d_mu = max_abs_diff(a.fatigue, b.fatigue);
  EXPECT_LE(d_theta, 1e-6);
  EXPECT_LE(d_mu, 1e-7);
  for (std::size_t k = 0; k < a.modes.size(); ++k) {
    ASSERT_EQ(a.modes[k], b.modes[k]) << "first mode difference at tick " << k;
  }

  const kneectl::CvodeStats& st = cvode.stats();
  std::printf("paper scenario: max|dtheta| %.3e rad, max|dmu| %.3e; wall rk4(10) %.3f s, cvode %.3f s\n", d_theta,
              d_mu, rk4_s, cvode_s);
  std::printf("cvode stats: steps %lld, rhs %lld, jac %lld, lin setups %lld, err-test fails %lld, newton iters %lld, "
              "newton conv fails %lld, reinits %lld\n",
              static_cast<long long>(st.steps), static_cast<long long>(st.rhs_evals),
              static_cast<long long>(st.jac_evals), static_cast<long long>(st.linear_setups),
              static_cast<long long>(st.error_test_failures), static_cast<long long>(st.nonlinear_iterations),
              static_cast<long long>(st.nonlinear_conv_failures), static_cast<long long>(st.reinits));
  RecordProperty("max_abs_dtheta_rad", std::to_string(d_theta));
  RecordProperty("max_abs_dmu", std::to_string(d_mu));
  EXPECT_EQ(st.reinits, 10000);
}

// knee_sweep's opt-in fast setting (docs/sweep.md): simulation.substeps 2,
// so the plant's RK4 and the controller's observer both take 2 steps per tick.
// Against the default cvode run (its controller observing with 10 substeps,
// as knee_sim --integrator cvode runs it) θ stays within the 1e-6 rad of
// test 1 and the mode sequence is the same.
TEST(CrossCheck, TwoSubstepsStayWithin1e6RadOfCvode) {
  const kneectl::ClosedLoopConfig<double> reference_cfg{};
  kneectl::ClosedLoopConfig<double> fast_cfg{};
  fast_cfg.substeps = 2;
  fast_cfg.controller.observer_substeps = 2;
  kneectl::Rk4Stepper<double> rk4{fast_cfg.substeps};
  CvodeStepper cvode;  // spec defaults
  const Trajectory a = kneectl_test::record_run(fast_cfg, rk4);
  const Trajectory b = kneectl_test::record_run(reference_cfg, cvode);
  ASSERT_EQ(a.result.status, kneectl::RunStatus::completed);
  ASSERT_EQ(b.result.status, kneectl::RunStatus::completed) << cvode.error_message();
  ASSERT_EQ(a.modes, b.modes);
  const double d_theta = max_abs_diff(a.theta_rad, b.theta_rad);
  std::printf("paper scenario, rk4(2) with a 2-substep observer vs cvode: max|dtheta| %.3e rad\n", d_theta);
  RecordProperty("max_abs_dtheta_rad", std::to_string(d_theta));
  EXPECT_LE(d_theta, 1e-6);
}

void expect_fourth_order(const std::array<double, substep_ladder.size()>& errors, const char* what) {
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    ASSERT_GT(errors[i + 1], 0.0);
    const double ratio = errors[i] / errors[i + 1];
    std::printf("%s: substeps %u -> %u: max|dtheta| %.4e -> %.4e, ratio %.2f\n", what, substep_ladder[i],
                substep_ladder[i + 1], errors[i], errors[i + 1], ratio);
    EXPECT_NEAR(ratio, expected_ratio, ratio_band)
        << what << ": substeps " << substep_ladder[i] << " -> " << substep_ladder[i + 1];
  }
}

TEST(CrossCheck, ClosedLoopRk4ConvergesAtFourthOrderAgainstCvode) {
  const kneectl::ClosedLoopConfig<double> cfg{};
  CvodeStepper cvode(reference_rtol, reference_atol);
  const Trajectory ref = kneectl_test::record_run(cfg, cvode);
  ASSERT_EQ(ref.result.status, kneectl::RunStatus::completed) << cvode.error_message();

  std::array<double, substep_ladder.size()> errors{};
  for (std::size_t i = 0; i < substep_ladder.size(); ++i) {
    kneectl::Rk4Stepper<double> rk4{substep_ladder[i]};
    const Trajectory t = kneectl_test::record_run(cfg, rk4);
    ASSERT_EQ(t.result.status, kneectl::RunStatus::completed);
    ASSERT_EQ(t.modes, ref.modes) << "substeps " << substep_ladder[i]
                                  << ": mode sequence differs, the closed loop is not comparable";
    errors[i] = max_abs_diff(t.theta_rad, ref.theta_rad);
  }

  // Is the reference good enough? rk4 with 64 substeps has an error ~8⁴ times
  // smaller than with 8; the reference must sit within 10 % of rk4(8)'s error of it.
  kneectl::Rk4Stepper<double> fine{64};
  const Trajectory fine_run = kneectl_test::record_run(cfg, fine);
  const double reference_error = max_abs_diff(fine_run.theta_rad, ref.theta_rad);
  std::printf("closed loop: |cvode(1e-14) - rk4(64)| = %.3e rad (rk4(8) error %.3e)\n", reference_error,
              errors.back());
  ASSERT_LE(reference_error, 0.1 * errors.back()) << "reference not accurate enough for the ratios";

  expect_fourth_order(errors, "closed loop");
}

// A fixed, controller-free command sequence: motor torque and stimulation
// change every 0.25 s (inputs jump at ticks, as in the loop), 4 s in all.
Trajectory run_open_loop(std::uint32_t rk4_substeps, CvodeStepper* cvode) {
  const kneectl::KneePlant<double> plant(kneectl::PlantParams<double>{});
  kneectl::Rk4Stepper<double> rk4{rk4_substeps};
  kneectl::PlantState<double> x = kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0);
  constexpr std::array<kneectl::PlantInput<double>, 8> commands{{
      {0.0, 0.9}, {25.0, 0.0}, {0.0, 0.4}, {-10.0, 0.7}, {5.0, 0.0}, {0.0, 1.0}, {40.0, 0.2}, {0.0, 0.0}}};
  constexpr int ticks = 400;
  constexpr int ticks_per_command = 25;
  Trajectory out;
  out.theta_rad.push_back(x[kneectl::state_index::theta]);
  for (int k = 0; k < ticks; ++k) {
    const auto& u = commands[static_cast<std::size_t>(k / ticks_per_command) % commands.size()];
    const bool ok = cvode != nullptr ? cvode->advance(plant, x, u, 0.01) : rk4.advance(plant, x, u, 0.01);
    EXPECT_TRUE(ok) << (cvode != nullptr ? cvode->error_message() : std::string("rk4"));
    if (!ok) break;
    out.theta_rad.push_back(x[kneectl::state_index::theta]);
  }
  return out;
}
TEST(CrossCheck, FixedCommandRk4ConvergesAtFourthOrderAgainstCvode) {
  CvodeStepper cvode(reference_rtol, reference_atol);
  const Trajectory ref = run_open_loop(0, &cvode);
  std::array<double, substep_ladder.size()> errors{};
  for (std::size_t i = 0; i < substep_ladder.size(); ++i) {
    errors[i] = max_abs_diff(run_open_loop(substep_ladder[i], nullptr).theta_rad, ref.theta_rad);
  }
  const double reference_error = max_abs_diff(run_open_loop(64, nullptr).theta_rad, ref.theta_rad);
  std::printf("fixed command: |cvode(1e-14) - rk4(64)| = %.3e rad (rk4(8) error %.3e)\n", reference_error,
              errors.back());
  ASSERT_LE(reference_error, 0.1 * errors.back()) << "reference not accurate enough for the ratios";
  expect_fourth_order(errors, "fixed command");
}

}  // namespace
