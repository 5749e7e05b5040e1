// Fatigue estimator (issue 15; fatigue_estimator.hpp) in the core: float
// against double, the safety path of a non-finite estimate, the covariance
// staying symmetric with a non-negative diagonal, missed ticks. The targets
// over the paper scenario are in tests/regression/fatigue_estimator_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace {

// The patient: tires faster (T_f 18 s, T_r 70 s), 20 % weaker; the
// controller's model is the paper's.
template <typename Scalar>
kneectl::ClosedLoopConfig<Scalar> tired_weaker() {
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.fatigue_source = kneectl::FatigueSource::estimator;
  cfg.plant.muscle.dynamics.fatigue_tau_s = Scalar(18);
  cfg.plant.muscle.dynamics.recovery_tau_s = Scalar(70);
  cfg.plant.muscle.c0 *= Scalar(0.8);
  cfg.plant.muscle.c1 *= Scalar(0.8);
  cfg.plant.muscle.c2 *= Scalar(0.8);
  return cfg;
}

template <typename Scalar>
std::vector<double> estimates(const kneectl::ClosedLoopConfig<Scalar>& cfg, double* max_gap = nullptr) {
  kneectl::ClosedLoop<Scalar> loop(cfg);
  std::vector<double> out;
  double gap = 0.0;
  const auto r = loop.run([&](const kneectl::TickRecord<Scalar>& rec) {
    out.push_back(static_cast<double>(rec.command.fatigue_estimate));
    gap = std::max(gap, static_cast<double>(std::abs(rec.command.fatigue_estimate - kneectl::fatigue_of(rec.state))));
    EXPECT_EQ(rec.command.fault, kneectl::FaultCause::none);
  });
  EXPECT_EQ(r.status, kneectl::RunStatus::completed);
  if (max_gap != nullptr) *max_gap = gap;
  return out;
}

// Stated tolerance: the float run's μ̂ stays within 1e-4 of the double run's
// at every tick of the 100 s mismatched run (measured: 8e-6) (the filter corrects both from
// the same θ, so float rounding does not accumulate), and within 1e-4 of the
// plant's μ with a nominal patient, as double must.
TEST(FatigueEstimator, FloatFollowsDouble) {
  const std::vector<double> d = estimates(tired_weaker<double>());
  const std::vector<double> f = estimates(tired_weaker<float>());
  ASSERT_EQ(d.size(), f.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) worst = std::max(worst, std::abs(d[k] - f[k]));
  std::printf("max |mu_hat(float) - mu_hat(double)| = %.3g\n", worst);
  EXPECT_LE(worst, 1e-4);

  kneectl::ClosedLoopConfig<float> nominal{};
  nominal.fatigue_source = kneectl::FatigueSource::estimator;
  double gap = 1.0;
  estimates(nominal, &gap);
  std::printf("nominal patient, float: max |mu - mu_hat| = %.3g\n", gap);
  EXPECT_LE(gap, 1e-4);
}

template <typename Scalar>
void a_non_finite_estimate_latches_the_fault() {
  kneectl::ControllerConfig<Scalar> cfg{};
  cfg.estimator.enabled = true;
  kneectl::HybridController<Scalar> ctrl(cfg);
  for (int k = 0; k < 200; ++k) ASSERT_EQ(ctrl.tick(Scalar(0.001) * static_cast<Scalar>(k)).fault, kneectl::FaultCause::none);
  // A covariance entry goes NaN (a bit flip, a bug): do no harm.
  kneectl::ControllerState<Scalar> s = ctrl.state();
  s.estimator.p[2 * kneectl::estimator_index::size + 3] = std::numeric_limits<Scalar>::quiet_NaN();
  ctrl.restore(s);
  const kneectl::Command<Scalar> cmd = ctrl.tick(Scalar(0.2));
  EXPECT_EQ(cmd.fault, kneectl::FaultCause::estimate_not_finite);
  EXPECT_TRUE(std::isnan(cmd.fatigue_estimate));
  EXPECT_EQ(cmd.u_fes, Scalar(0));
  EXPECT_EQ(cmd.motor_torque_Nm, Scalar(0));
  EXPECT_EQ(ctrl.tick(Scalar(0.2)).fault, kneectl::FaultCause::estimate_not_finite);  // latched
}
TEST(FatigueEstimator, NonFiniteEstimateLatchesTheFaultDouble) { a_non_finite_estimate_latches_the_fault<double>(); }
TEST(FatigueEstimator, NonFiniteEstimateLatchesTheFaultFloat) { a_non_finite_estimate_latches_the_fault<float>(); }

template <typename Scalar>
void covariance_stays_symmetric() {
  kneectl::ClosedLoop<Scalar> loop(tired_weaker<Scalar>());
  Scalar worst_asymmetry(0), least_diagonal(1);
  loop.run([&](const kneectl::TickRecord<Scalar>&) {
    const auto& p = loop.controller().state().estimator.p;
    constexpr int n = kneectl::estimator_index::size;
    for (int i = 0; i < n; ++i) {
      least_diagonal = std::min(least_diagonal, p[i * n + i]);
      for (int j = 0; j < n; ++j) worst_asymmetry = std::max(worst_asymmetry, std::abs(p[i * n + j] - p[j * n + i]));
    }
  });
  EXPECT_EQ(worst_asymmetry, Scalar(0));  // symmetrised after every step
  EXPECT_GE(least_diagonal, Scalar(0));
}
TEST(FatigueEstimator, CovarianceStaysSymmetricWithNonNegativeDiagonalDouble) { covariance_stays_symmetric<double>(); }
TEST(FatigueEstimator, CovarianceStaysSymmetricWithNonNegativeDiagonalFloat) { covariance_stays_symmetric<float>(); }

TEST(FatigueEstimator, MissedTicksArePredictedWithTheHeldCommands) {
  kneectl::ControllerConfig<double> cfg{};
  cfg.estimator.enabled = true;
  kneectl::HybridController<double> a(cfg), b(cfg), c(cfg);
  for (int k = 0; k < 300; ++k) {
    a.tick(0.002 * k);
    b.tick(0.002 * k);
    c.tick(0.002 * k);
  }
  // b misses 3 ticks; the estimator predicts over them with the commands
  // held, so its muscle tires on, close to a's, which ran them with its own
  // PID (a slightly different u), and unlike c's, which ignores the gap.
  for (int k = 300; k < 303; ++k) a.tick(0.6);
  kneectl::SensorSample<double> s{};
  s.theta_rad = 0.6;
  s.missed_ticks = 3;
  const auto cb = b.tick(s);
  const auto ca = a.tick(0.6);
  const auto cc = c.tick(0.6);
  EXPECT_EQ(cb.fault, kneectl::FaultCause::none);
  EXPECT_NEAR(cb.fatigue_estimate, ca.fatigue_estimate, 1e-3);
  EXPECT_LT(cb.fatigue_estimate, cc.fatigue_estimate);
  EXPECT_TRUE(std::isfinite(cb.fatigue_std));
}

TEST(FatigueEstimator, ASampleTheSupervisorFaultsDoesNotReachTheFilter) {
  kneectl::ControllerConfig<double> cfg{};
  cfg.estimator.enabled = true;
  kneectl::HybridController<double> ctrl(cfg);
  for (int k = 0; k < 300; ++k) ASSERT_EQ(ctrl.tick(0.002 * k).fault, kneectl::FaultCause::none);
  const double theta_before = ctrl.state().estimator.z[kneectl::estimator_index::theta];
  const auto cmd = ctrl.tick(0.6 + 0.5);  // 29 deg off in one tick: a spike
  EXPECT_EQ(cmd.fault, kneectl::FaultCause::measurement_jump);
  // Only the prediction moved θ̂ (by ω̂ dt, well under a degree), not the spike.
  EXPECT_NEAR(ctrl.state().estimator.z[kneectl::estimator_index::theta], theta_before, 0.01);
}

TEST(FatigueEstimator, ObserverReportsNoUncertainty) {
  kneectl::HybridController<double> ctrl(kneectl::ControllerConfig<double>{});
  EXPECT_TRUE(std::isnan(ctrl.tick(0.0).fatigue_std));
  EXPECT_TRUE(std::isnan(ctrl.fatigue_std()));
  EXPECT_EQ(ctrl.strength_estimate(), 1.0);
}

}  // namespace
