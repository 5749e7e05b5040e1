// Fatigue observer (spec §4 step 6): with nominal parameters it reproduces
// the plant's μ; with a mismatched plant it does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kneectl/closed_loop.hpp"
#include "kneectl/rk4.hpp"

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

namespace {

// The observer's RK4, written for the model's structure, against the plain
// RK4 of the shared rates: the same method, so they differ by rounding only.
template <typename Scalar>
void expect_matches_generic_rk4(Scalar tolerance) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const kneectl::MuscleDynamicsParams<Scalar> p{};
  const auto rates = kneectl::MuscleRateConstants<Scalar>::from(p);
  for (const std::uint32_t substeps : {1u, 3u, 10u}) {
    const kneectl::FatigueObserver<Scalar> obs(p, Scalar(0.01), substeps);
    for (const Scalar u : {Scalar(0), Scalar(0.073), Scalar(0.5), Scalar(1)}) {
      for (const Scalar alpha : {Scalar(0), Scalar(0.2), Scalar(0.9)}) {
        for (const Scalar deficit : {Scalar(0), Scalar(0.05), Scalar(0.6)}) {
          const auto rhs = [&](const Vec2& z) {
            const auto r = kneectl::muscle_rates(rates, z[0], z[1], u);
            return Vec2(r.activation_per_s, r.fatigue_deficit_per_s);
          };
          Vec2 generic(alpha, deficit);
          kneectl::FatigueObserverState<Scalar> s{alpha, deficit};
          for (int tick = 0; tick < 100; ++tick) {
            generic = kneectl::rk4_integrate(generic, Scalar(0.01), substeps, rhs);
            obs.advance(s, u);
          }
          EXPECT_NEAR(s.activation, generic[0], tolerance) << "u " << u << " alpha " << alpha;
          EXPECT_NEAR(s.fatigue_deficit, generic[1], tolerance) << "u " << u << " deficit " << deficit;
        }
      }
    }
  }
}

TEST(FatigueObserver, IsPlainRk4UpToRoundingDouble) { expect_matches_generic_rk4<double>(1e-14); }  // measured worst 6.7e-16
TEST(FatigueObserver, IsPlainRk4UpToRoundingFloat) { expect_matches_generic_rk4<float>(1e-6f); }  // measured worst 4.8e-7, 4 ulps of 1.0

}  // namespace
