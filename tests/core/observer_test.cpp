// Fatigue observer (spec §4 step 6): with nominal parameters it reproduces
// the plant's μ; with a mismatched plant it does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kneectl/closed_loop.hpp"

namespace {

double max_observer_gap(const kneectl::ClosedLoopConfig<double>& cfg) {
  kneectl::ClosedLoop<double> loop(cfg);
  double gap = 0.0;
  const auto result = loop.run([&](const kneectl::TickRecord<double>& r) {
    gap = std::max(gap, std::abs(r.command.fatigue_estimate - kneectl::fatigue_of(r.state)));
  });
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  return gap;
}

TEST(FatigueObserver, EqualsThePlantWithNominalParameters) {
  EXPECT_LE(max_observer_gap(kneectl::ClosedLoopConfig<double>{}), 1e-12);
}

TEST(FatigueObserver, DiffersWhenThePlantFatiguesFaster) {
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.plant.muscle.dynamics.fatigue_tau_s = 20.0;  // the patient tires faster than the model says
  EXPECT_GT(max_observer_gap(cfg), 1e-3);
}

TEST(FatigueObserver, AdvanceMatchesTheClosedFormAtConstantActivation) {
  const kneectl::MuscleDynamicsParams<double> p{};
  const kneectl::FatigueObserver<double> obs(p, 0.01, 10);
  const double alpha = 0.2;
  kneectl::FatigueObserverState<double> s{alpha, 0.0};
  for (int k = 0; k < 2000; ++k) obs.advance(s, alpha);
  const double a = p.mu_min * alpha / p.fatigue_tau_s + (1 - alpha) / p.recovery_tau_s;
  const double b = alpha / p.fatigue_tau_s + (1 - alpha) / p.recovery_tau_s;
  EXPECT_NEAR(s.fatigue(), a / b + (1 - a / b) * std::exp(-b * 20.0), 1e-9);
}

}  // namespace
