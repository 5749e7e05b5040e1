// The firmware-grade estimator (fatigue_estimator_fast.hpp) against the
// reference form (fatigue_estimator.hpp), tick by tick (issue 24): a 100 s
// closed loop of the tired, 20 % weaker patient (reference estimator, double)
// gives the samples θ_k and the commands; both forms are fed the same
// sequence (correct with θ_k, predict with tick k's commands) and compared
// after every tick, in double and in float, with and without the disturbance
// state. The replayed reference reproduces the loop's own μ̂ bit for bit, so
// the sequence is the controller's.
//
// Tolerances, from fatigue_estimator_fast.hpp's analysis:
//  - double: the fast form differs by its mean's RK4 steps only (5 ms against
//    1 ms): a relative local error <= 2e-8 of each tick's change, which the
//    filter's correction keeps from accumulating; bound μ̂ and d̂/(m g l_c)
//    within 1e-6 (50x the per-tick figure: the filter's memory, its
//    correction gain on δ times the angle error, is below 50 ticks' worth).
//  - float: both forms round at float's 6e-8; the reference float run itself
//    is within 1e-4 of double (the figure, estimator_test.cpp) and
//    the firmware's fast float run must be within 1e-5 of the host float
//    run (the QEMU figure): that is the bound here, on μ̂; and the
//    fast float form is within the float/double 1e-4 of the reference double.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#include "kneectl/closed_loop.hpp"
#include "kneectl/fatigue_estimator_fast.hpp"

namespace {

struct Step {
  double theta_rad, torque_Nm, u_fes, mu_hat;
};

template <typename Scalar>
kneectl::ClosedLoopConfig<Scalar> tired_weaker(double disturbance_noise) {
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.fatigue_source = kneectl::FatigueSource::estimator;
  cfg.controller.estimator.disturbance_noise_Nm_per_sqrt_s = static_cast<Scalar>(disturbance_noise);
  cfg.plant.muscle.dynamics.fatigue_tau_s = Scalar(18);
  cfg.plant.muscle.dynamics.recovery_tau_s = Scalar(70);
  cfg.plant.muscle.c0 *= Scalar(0.8);
  cfg.plant.muscle.c1 *= Scalar(0.8);
  cfg.plant.muscle.c2 *= Scalar(0.8);
  return cfg;
}

std::vector<Step> trace(const kneectl::ClosedLoopConfig<double>& cfg) {
  kneectl::ClosedLoop<double> loop(cfg);
  std::vector<Step> out;
  loop.run([&](const kneectl::TickRecord<double>& rec) {
    out.push_back({rec.state[kneectl::state_index::theta], rec.command.motor_torque_Nm, rec.command.u_fes,
                   rec.command.fatigue_estimate});
  });
  return out;
}

struct Gaps {
  double mu = 0, theta = 0, disturbance = 0, fatigue_std = 0;
  double mu_vs_double_reference = 0;
};

template <typename Scalar>
Gaps compare(double disturbance_noise, const std::vector<Step>& steps) {
  const kneectl::ClosedLoopConfig<Scalar> cfg = tired_weaker<Scalar>(disturbance_noise);
  const kneectl::PlantParams<Scalar> model = cfg.controller.model;
  const kneectl::FatigueEstimatorConfig<Scalar> ecfg = cfg.controller.estimator;
  const Scalar dt = Scalar(1) / static_cast<Scalar>(cfg.controller.rate_hz);
  const kneectl::FatigueEstimator<Scalar> ref(model, ecfg, dt, cfg.controller.observer_substeps);
  const kneectl::FastFatigueEstimator<Scalar> fast(model, ecfg, dt, cfg.controller.observer_substeps);
  kneectl::FatigueEstimatorState<Scalar> rs{};
  kneectl::FastFatigueEstimatorState<Scalar> fs{};
  ref.reset(rs);
  fast.reset(fs);
  const double limit = static_cast<double>(kneectl::disturbance_limit_Nm(model));
  Gaps g;
  for (const Step& k : steps) {
    ref.correct(rs, static_cast<Scalar>(k.theta_rad));
    fast.correct(fs, static_cast<Scalar>(k.theta_rad));
    if constexpr (std::is_same_v<Scalar, double>) {
      EXPECT_EQ(rs.fatigue(), k.mu_hat);  // the controller's sequence
    }
    g.mu = std::max(g.mu, std::fabs(static_cast<double>(fs.fatigue() - rs.fatigue())));
    g.theta = std::max(g.theta, std::fabs(static_cast<double>(fs.z[0] - rs.z[0])));
    g.disturbance = std::max(g.disturbance, std::fabs(static_cast<double>(fs.disturbance() - rs.disturbance())) / limit);
    g.fatigue_std = std::max(g.fatigue_std, std::fabs(static_cast<double>(fs.fatigue_std() - rs.fatigue_std())));
    g.mu_vs_double_reference = std::max(g.mu_vs_double_reference, std::fabs(static_cast<double>(fs.fatigue()) - k.mu_hat));
    EXPECT_TRUE(fs.finite());
    ref.predict(rs, static_cast<Scalar>(k.torque_Nm), static_cast<Scalar>(k.u_fes));
    fast.predict(fs, static_cast<Scalar>(k.torque_Nm), static_cast<Scalar>(k.u_fes));
  }
  return g;
}

void check(double disturbance_noise) {
  const std::vector<Step> steps = trace(tired_weaker<double>(disturbance_noise));
  ASSERT_GT(steps.size(), 10000u);
  const Gaps d = compare<double>(disturbance_noise, steps);
  const Gaps f = compare<float>(disturbance_noise, steps);
  std::printf("disturbance noise %.2f: double: max |mu fast - ref| %.3g, theta %.3g rad, d/mgl %.3g, fatigue_std %.3g\n",
              disturbance_noise, d.mu, d.theta, d.disturbance, d.fatigue_std);
  std::printf("  float: max |mu fast - ref| %.3g, theta %.3g rad, d/mgl %.3g, fatigue_std %.3g; fast float - ref double %.3g\n",
              f.mu, f.theta, f.disturbance, f.fatigue_std, f.mu_vs_double_reference);
  EXPECT_LE(d.mu, 1e-6);
  EXPECT_LE(d.disturbance, 1e-6);
  EXPECT_LE(f.mu, 1e-5);
  EXPECT_LE(f.mu_vs_double_reference, 1e-4);
}

TEST(FastFatigueEstimator, FollowsTheReferenceTickByTick) { check(0.0); }
TEST(FastFatigueEstimator, FollowsTheReferenceWithTheDisturbanceState) { check(0.14); }

// Its shortcuts keep P exactly symmetric by construction (one triangle) and
// the state trivially copyable and smaller than the reference's.
TEST(FastFatigueEstimator, StateIsSmallAndPlain) {
  static_assert(std::is_trivially_copyable_v<kneectl::FastFatigueEstimatorState<float>>);
  static_assert(sizeof(kneectl::FastFatigueEstimatorState<float>) < sizeof(kneectl::FatigueEstimatorState<float>));
  const kneectl::FastFatigueEstimator<double> fast(kneectl::PlantParams<double>{},
                                                   kneectl::FatigueEstimatorConfig<double>{}, 0.01, 10);
  EXPECT_EQ(fast.mean_substeps(), 2u);  // 10 ms in steps of at most 5 ms
}

}  // namespace
