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
//  - double: the fast form differs by its mean's RK4 step only (h = 10 ms
//    against 1 ms): a relative local error <= ε = (15 h)^5/5! (6.3e-7) of
//    each tick's change, which the filter's correction keeps from
//    accumulating: bound μ̂ and d̂/(m g l_c) within 50 ε (the filter's
//    memory of an angle error is below 50 ticks: its θ gain K0 >= 0.02).
//  - float: both forms round at float's 6e-8; the reference float run itself
//    is within 1e-4 of double (the figure, estimator_test.cpp) and
//    the firmware's fast float run must be within 1e-5 of the host float
//    run (the QEMU figure): that is the bound here, on μ̂; and the
//    fast float form is within the float/double 1e-4 of the reference double.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  // The patient of estimator_test.cpp (T_f 18 s, T_r 70 s, eq 3 x 0.8); the
  // controller's model stays the paper's.
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.fatigue_source = kneectl::FatigueSource::estimator;
  cfg.controller.estimator.disturbance_noise_Nm_per_sqrt_s = static_cast<Scalar>(disturbance_noise);
  kneectl::MuscleParams<Scalar>& patient = cfg.plant.muscle;
  patient.dynamics.fatigue_tau_s = Scalar(18);
  patient.dynamics.recovery_tau_s = Scalar(70);
  for (Scalar* c : {&patient.c0, &patient.c1, &patient.c2}) *c *= Scalar(0.8);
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
  double min_theta_gain = 1;  // K0 = P00 / (P00 + R) before each correction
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
  const double r = static_cast<double>(ecfg.angle_noise_rad) * static_cast<double>(ecfg.angle_noise_rad);
  for (const Step& k : steps) {
    if (fs.started) {
      const double p00 = static_cast<double>(fs.p[0]);
      g.min_theta_gain = std::min(g.min_theta_gain, p00 / (p00 + r));
    }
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
  const double h_s = 0.01 / static_cast<double>(kneectl::FastFatigueEstimator<double>(
                                 kneectl::PlantParams<double>{}, kneectl::FatigueEstimatorConfig<double>{}, 0.01, 10)
                                                   .mean_substeps());
  const double epsilon = std::pow(15.0 * h_s, 5) / 120.0;
  std::printf("  min K0 %.3g (>= 0.02: an angle error fades within 50 ticks)\n", d.min_theta_gain);
  EXPECT_GE(d.min_theta_gain, 0.02);
  EXPECT_LE(d.mu, 50.0 * epsilon);
  EXPECT_LE(d.disturbance, 50.0 * epsilon);
  EXPECT_LE(f.mu, 1e-5);
  EXPECT_LE(f.mu_vs_double_reference, 1e-4);
}

TEST(FastFatigueEstimator, FollowsTheReferenceTickByTick) { check(0.0); }
TEST(FastFatigueEstimator, FollowsTheReferenceWithTheDisturbanceState) { check(0.14); }

// Every shortcut but the step size is exact: the reference run at one RK4
// step per tick (substeps = 1, the fast form's step) must give the same z,
// d̂ and all of P up to rounding after every correction and prediction. The
// scale of each difference is its entry's own size: σ_i σ_j for P(i, j)
// (correlations), max(|x|, σ_i) for a state. 1e-9 of that is rounding
// (1e-16 per operation) with a millionfold margin, and a wrong cross term,
// a dropped non-zero of F or a mis-packed entry shows at 1e-3 or more.
struct ExactGaps {
  double state = 0, covariance = 0;
};

template <typename Ref, typename Fast>
void note_gaps(const Ref& rs, const Fast& fs, bool with_disturbance, ExactGaps& g) {
  constexpr int n = static_cast<int>(kneectl::estimator_index::size);
  const int m = with_disturbance ? n + 1 : n;
  const auto ref_p = [&](int i, int j) {
    if (i < n && j < n) return rs.p[i * n + j];
    if (i == n && j == n) return rs.p_dd;
    return rs.p_zd[i < n ? i : j];
  };
  const auto ref_x = [&](int i) { return i < n ? rs.z[i] : rs.disturbance_Nm; };
  const auto fast_x = [&](int i) { return i < n ? fs.z[i] : fs.disturbance_Nm; };
  for (int i = 0; i < m; ++i) {
    const double sigma_i = std::sqrt(ref_p(i, i));
    g.state = std::max(g.state, std::fabs(fast_x(i) - ref_x(i)) / std::max(std::fabs(ref_x(i)), sigma_i));
    for (int j = i; j < m; ++j)
      g.covariance = std::max(g.covariance, std::fabs(fs.covariance(i, j) - ref_p(i, j)) / (sigma_i * std::sqrt(ref_p(j, j))));
  }
}

void check_exact_at_one_step(double disturbance_noise) {
  const kneectl::ClosedLoopConfig<double> cfg = tired_weaker<double>(disturbance_noise);
  const std::vector<Step> steps = trace(cfg);
  const double dt = 1.0 / cfg.controller.rate_hz;
  const kneectl::FatigueEstimator<double> ref(cfg.controller.model, cfg.controller.estimator, dt, 1);
  const kneectl::FastFatigueEstimator<double> fast(cfg.controller.model, cfg.controller.estimator, dt, 1);
  ASSERT_EQ(fast.mean_substeps(), 1);
  kneectl::FatigueEstimatorState<double> rs{};
  kneectl::FastFatigueEstimatorState<double> fs{};
  ref.reset(rs);
  fast.reset(fs);
  ExactGaps g;
  const bool with_d = disturbance_noise > 0;
  for (const Step& k : steps) {
    ref.correct(rs, k.theta_rad);
    fast.correct(fs, k.theta_rad);
    note_gaps(rs, fs, with_d, g);
    ref.predict(rs, k.torque_Nm, k.u_fes);
    fast.predict(fs, k.torque_Nm, k.u_fes);
    note_gaps(rs, fs, with_d, g);
  }
  std::printf("disturbance noise %.2f, one step per tick: max state gap %.3g, covariance gap %.3g (of their scales)\n",
              disturbance_noise, g.state, g.covariance);
  EXPECT_LE(g.state, 1e-9);
  EXPECT_LE(g.covariance, 1e-9);
}

TEST(FastFatigueEstimator, EqualsTheReferenceAtOneStepPerTick) { check_exact_at_one_step(0.0); }
TEST(FastFatigueEstimator, EqualsTheReferenceAtOneStepPerTickWithTheDisturbanceState) { check_exact_at_one_step(0.14); }

// d̂ stays within ±m g l_c in both forms: a sensor that reads 0.3 rad
// further than the model can explain for 30 s (the motor holding on)
// drives d̂ to the bound, and both forms stop at it exactly.
TEST(FastFatigueEstimator, BothFormsHoldTheDisturbanceAtItsBound) {
  kneectl::ClosedLoopConfig<double> cfg = tired_weaker<double>(5.0);
  const double dt = 1.0 / cfg.controller.rate_hz;
  const kneectl::PlantParams<double>& model = cfg.controller.model;
  const double limit = kneectl::disturbance_limit_Nm(model);
  ASSERT_GT(limit, 15.0);  // 4.23 kg x 10 m/s^2 x 0.37 m = 15.65 N m
  const kneectl::FatigueEstimator<double> ref(model, cfg.controller.estimator, dt, 10);
  const kneectl::FastFatigueEstimator<double> fast(model, cfg.controller.estimator, dt, 10);
  kneectl::FatigueEstimatorState<double> rs{};
  kneectl::FastFatigueEstimatorState<double> fs{};
  ref.reset(rs);
  fast.reset(fs);
  double ref_max = 0, fast_max = 0;
  for (int k = 0; k < 3000; ++k) {
    const double theta_rad = k == 0 ? 0.0 : 1.5;  // far beyond where 0 N m leaves a hanging shank
    ref.correct(rs, theta_rad);
    fast.correct(fs, theta_rad);
    ref_max = std::max(ref_max, std::fabs(rs.disturbance()));
    fast_max = std::max(fast_max, std::fabs(fs.disturbance()));
    ref.predict(rs, 0.0, 0.0);
    fast.predict(fs, 0.0, 0.0);
  }
  EXPECT_EQ(ref_max, limit);
  EXPECT_EQ(fast_max, limit);
  EXPECT_TRUE(rs.finite());
  EXPECT_TRUE(fs.finite());
}

// A model that has no gravity torque cannot bound d̂: validation refuses the
// disturbance state with it, in the estimator's section.
TEST(FastFatigueEstimator, NoGravityTorqueRefusesTheDisturbanceState) {
  kneectl::ControllerConfig<double> c{};
  c.estimator.enabled = true;
  c.estimator.disturbance_noise_Nm_per_sqrt_s = 0.14;
  ASSERT_TRUE(c.validate().ok());
  c.model.shank.gravity_mps2 = 0.0;
  const kneectl::ParamError e = c.validate();
  ASSERT_FALSE(e.ok());
  EXPECT_STREQ(e.field, "disturbance_noise_Nm_per_sqrt_s");
  EXPECT_STREQ(e.section, "estimator");
  c.estimator.disturbance_noise_Nm_per_sqrt_s = 0.0;  // the filter without d needs no bound
  EXPECT_TRUE(c.validate().ok());
  c.model.shank.gravity_mps2 = -10.0;  // a bound is its size: |m g l_c|
  c.estimator.disturbance_noise_Nm_per_sqrt_s = 0.14;
  EXPECT_TRUE(c.validate().ok());
  EXPECT_EQ(kneectl::disturbance_limit_Nm(c.model), 4.23 * 10.0 * 0.37);
}

// The estimator targets (issue 15, tests/regression/fatigue_estimator_test.cpp
// for the reference in double) for the fast form in float, the firmware's
// arithmetic: a float closed loop gives the (noisy) samples and commands,
// the fast form is fed them, and its μ̂ and ŝ are held to the true patient.
// Thresholds from the issue: nominal <= 1e-4 over the run; tired and 20 %
// weaker <= 0.015 after 10 s; with 0.1° of sensor noise <= 0.03; ŝ within
// 2 % of 0.8 after 10 s of stimulation.
struct NoisyPath : kneectl::PerfectPath<float> {
  float noise_rad = 0.0f;
  std::uint64_t lcg = 0x853c49e6748fea9bull;
  std::vector<float> sensed;
  kneectl::SensorSample<float> sense(std::uint64_t tick, const kneectl::PlantState<float>& x) noexcept {
    kneectl::SensorSample<float> sample = kneectl::PerfectPath<float>::sense(tick, x);
    // Approximately normal: the sum of 12 uniforms in [0, 1) less 6 has σ 1.
    double sum = -6.0;
    for (int i = 0; i < 12; ++i) {
      lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
      sum += static_cast<double>(lcg >> 11) * 0x1.0p-53;
    }
    sample.theta_rad += noise_rad * static_cast<float>(sum);
    sensed.push_back(sample.theta_rad);
    return sample;
  }
};

struct FloatTargets {
  double max_gap = 0, max_gap_from_10s = 0, strength_after_10s_stim = -1;
};

FloatTargets fast_float_targets(const kneectl::ClosedLoopConfig<float>& cfg, float noise_deg) {
  kneectl::ClosedLoop<float> loop(cfg);
  NoisyPath path;
  path.noise_rad = noise_deg * 3.14159265f / 180.0f;
  std::vector<Step> steps;
  std::vector<double> mu;
  kneectl::Rk4Stepper<float> rk4{10};
  loop.run(rk4, [&](const kneectl::TickRecord<float>& rec) {
    steps.push_back({0.0, rec.command.motor_torque_Nm, rec.command.u_fes, rec.command.fatigue_estimate});
    mu.push_back(static_cast<double>(kneectl::fatigue_of(rec.state)));
  }, path);
  EXPECT_EQ(path.sensed.size(), steps.size());
  const float dt = 1.0f / cfg.controller.rate_hz;
  const kneectl::FastFatigueEstimator<float> fast(cfg.controller.model, cfg.controller.estimator, dt, 10);
  kneectl::FastFatigueEstimatorState<float> fs{};
  fast.reset(fs);
  FloatTargets t;
  double stimulated_s = 0.0;
  for (std::size_t k = 0; k < steps.size() && k < path.sensed.size(); ++k) {
    fast.correct(fs, path.sensed[k]);
    const double gap = std::fabs(mu[k] - static_cast<double>(fs.fatigue()));
    t.max_gap = std::max(t.max_gap, gap);
    if (static_cast<double>(k) * static_cast<double>(dt) >= 10.0) t.max_gap_from_10s = std::max(t.max_gap_from_10s, gap);
    if (stimulated_s >= 10.0 - 1e-6 && t.strength_after_10s_stim < 0) t.strength_after_10s_stim = fs.strength();
    if (steps[k].u_fes > 0.0) stimulated_s += static_cast<double>(dt);
    fast.predict(fs, static_cast<float>(steps[k].torque_Nm), static_cast<float>(steps[k].u_fes));
  }
  return t;
}

TEST(FastFatigueEstimator, MeetsTheEstimatorTargetsInFloat) {
  kneectl::ClosedLoopConfig<float> nominal{};
  nominal.fatigue_source = kneectl::FatigueSource::estimator;
  const FloatTargets n = fast_float_targets(nominal, 0.0f);
  const FloatTargets tired = fast_float_targets(tired_weaker<float>(0.0), 0.0f);
  const FloatTargets noisy = fast_float_targets(tired_weaker<float>(0.0), 0.1f);
  std::printf("fast form, float: nominal max|mu - mu_hat| %.3g; tired+weaker %.4f after 10 s, strength %.4f; "
              "with 0.1 deg noise %.4f\n",
              n.max_gap, tired.max_gap_from_10s, tired.strength_after_10s_stim, noisy.max_gap_from_10s);
  EXPECT_LE(n.max_gap, 1e-4);
  EXPECT_LE(tired.max_gap_from_10s, 0.015);
  EXPECT_LE(noisy.max_gap_from_10s, 0.03);
  EXPECT_NEAR(tired.strength_after_10s_stim / 0.8, 1.0, 0.02);
}

// Its shortcuts keep P exactly symmetric by construction (one triangle) and
// the state trivially copyable and smaller than the reference's.
TEST(FastFatigueEstimator, StateIsSmallAndPlain) {
  static_assert(std::is_trivially_copyable_v<kneectl::FastFatigueEstimatorState<float>>);
  static_assert(sizeof(kneectl::FastFatigueEstimatorState<float>) < sizeof(kneectl::FatigueEstimatorState<float>));
  const kneectl::FastFatigueEstimator<double> fast(kneectl::PlantParams<double>{},
                                                   kneectl::FatigueEstimatorConfig<double>{}, 0.01, 10);
  EXPECT_EQ(fast.mean_substeps(), 1u);  // 10 ms in steps of at most 10 ms
  const kneectl::FastFatigueEstimator<double> at_50_hz(kneectl::PlantParams<double>{},
                                                       kneectl::FatigueEstimatorConfig<double>{}, 0.02, 10);
  EXPECT_EQ(at_50_hz.mean_substeps(), 2u);
}

}  // namespace
