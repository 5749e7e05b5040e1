// PID options of issue 10 item 2 (docs/pid.md): anti-windup (conditional
// integration, back-calculation), integral clamp, derivative filter and
// derivative on measurement, applied output limits, bumpless initialisation.
// Each option has a test that fails without it; the neutral configuration is
// checked bit for bit against the formula of spec §4.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "kneectl/closed_loop.hpp"
#include "kneectl/controller.hpp"
#include "kneectl/pid.hpp"

#include "scalar_test_support.hpp"

namespace {

using kneectl::AntiWindup;
using kneectl::DerivativeOn;
using kneectl::Pid;
using kneectl::PidConfig;
using kneectl::PidOutputLimits;
using kneectl::PidState;

template <typename Scalar>
class PidOptions : public ::testing::Test {};
TYPED_TEST_SUITE(PidOptions, kneectl::test::Scalars);

template <typename Scalar>
constexpr Scalar kDt = Scalar(0.01);

template <typename Scalar>
constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();

// Relative tolerance for comparing a closed form with the iterated update.
template <typename Scalar>
constexpr Scalar kTol = std::is_same_v<Scalar, float> ? Scalar(2e-5) : Scalar(1e-12);

template <typename Scalar>
auto bits(Scalar v) {
  if constexpr (std::is_same_v<Scalar, float>) {
    return std::bit_cast<std::uint32_t>(v);
  } else {
    return std::bit_cast<std::uint64_t>(v);
  }
}

// The FES loop of the paper: u in [0, 1].
template <typename Scalar>
PidConfig<Scalar> fes_config() {
  return PidConfig<Scalar>{{Scalar(1.87), Scalar(0.65), Scalar(0.92)}, Scalar(0), Scalar(1)};
}

// ---- neutral defaults --------------------------------------------------------

TYPED_TEST(PidOptions, NeutralOptionsGiveTheOldFormulaBitForBit) {
  using S = TypeParam;
  std::mt19937_64 rng(20240610);
  std::uniform_real_distribution<S> gain(S(0), S(500)), err(S(-2), S(2)), rate(S(-50), S(50)), dt(S(1e-4), S(0.05));
  for (int config = 0; config < 200; ++config) {
    PidConfig<S> c{{gain(rng), gain(rng), gain(rng)}};
    if (config % 2 == 1) {  // half bounded, half unbounded (the motor in paper mode)
      const S a = err(rng) * S(100), b = err(rng) * S(100);
      c.output_min = std::min(a, b);
      c.output_max = std::max(a, b);
    }
    const Pid<S> pid(c);
    PidState<S> s{};
    S old_integral = S(0);  // spec §4: I ← I + e dt; y = kp e + ki I + kd D, clamped
    for (int k = 0; k < 500; ++k) {
      const S e = err(rng), d = rate(rng), h = dt(rng);
      const S rate_used = pid.derivative_rate(s, d, rate(rng), h);
      ASSERT_EQ(bits(rate_used), bits(d));
      const auto t = pid.update(s, e, rate_used, h);
      old_integral += e * h;
      const S old_unclamped = c.gains.kp * e + c.gains.ki * old_integral + c.gains.kd * d;
      ASSERT_EQ(bits(s.integral_rad_s), bits(old_integral)) << config << " " << k;
      ASSERT_EQ(bits(t.unclamped), bits(old_unclamped)) << config << " " << k;
      ASSERT_EQ(bits(t.output), bits(std::clamp(old_unclamped, c.output_min, c.output_max))) << config << " " << k;
    }
  }
}

// ---- conditional integration -------------------------------------------------

TYPED_TEST(PidOptions, ConditionalIntegrationFreezesOnlyInTheSaturatingDirection) {
  using S = TypeParam;
  PidConfig<S> c = fes_config<S>();
  c.anti_windup = AntiWindup::conditional_integration;
  const Pid<S> pid(c);
  PidState<S> s{};
  // e = 1 rad: P alone asks for u = 1.87 > 1, and the increment pushes up: frozen.
  for (int k = 0; k < 1000; ++k) EXPECT_EQ(pid.update(s, S(1), S(0), kDt<S>).output, S(1));
  EXPECT_EQ(s.integral_rad_s, S(0));
  // Without the option the same 10 s wind up 10 rad·s.
  const Pid<S> plain(fes_config<S>());
  PidState<S> p{};
  for (int k = 0; k < 1000; ++k) static_cast<void>(plain.update(p, S(1), S(0), kDt<S>));
  EXPECT_NEAR(p.integral_rad_s, S(10), S(1e-3));

  // Saturated high but the error has turned: the increment unwinds, so it is taken.
  s.integral_rad_s = S(3);  // ki·I = 1.95: u_unsat = 1.95 − 0.187 > 1
  const auto t = pid.update(s, S(-0.1), S(0), kDt<S>);
  EXPECT_GT(t.unclamped, S(1));
  EXPECT_EQ(s.integral_rad_s, S(3) - S(0.1) * kDt<S>);
  // Saturated low (u_unsat < 0) with a negative error: frozen; positive error: taken.
  s.integral_rad_s = S(0);
  static_cast<void>(pid.update(s, S(-0.5), S(0), kDt<S>));
  EXPECT_EQ(s.integral_rad_s, S(0));
  s.integral_rad_s = S(-2);
  static_cast<void>(pid.update(s, S(0.1), S(0), kDt<S>));
  EXPECT_EQ(s.integral_rad_s, S(-2) + S(0.1) * kDt<S>);
  // Inside the limits it integrates as usual.
  s.integral_rad_s = S(0);
  static_cast<void>(pid.update(s, S(0.1), S(0), kDt<S>));
  EXPECT_EQ(s.integral_rad_s, S(0.1) * kDt<S>);
}

TYPED_TEST(PidOptions, ConditionalIntegrationJudgesTheOutputWithThisTicksIncrement) {
  using S = TypeParam;
  // Pure I loop at the edge: u = ki·I = 1 − ki·e·dt/2 would cross 1 with this
  // increment. Only the half of it that brings u to 1 is taken (issue 20;
  // before, none of it, and u stayed at 1 − dt/2).
  PidConfig<S> c{{S(0), S(1), S(0)}, S(0), S(1)};
  c.anti_windup = AntiWindup::conditional_integration;
  const Pid<S> pid(c);
  PidState<S> s{S(1) - S(0.5) * kDt<S>};
  EXPECT_EQ(pid.update(s, S(1), S(0), kDt<S>).output, S(1));
  EXPECT_EQ(s.integral_rad_s, S(1));
  // At the limit already: nothing more is taken.
  EXPECT_EQ(pid.update(s, S(1), S(0), kDt<S>).output, S(1));
  EXPECT_EQ(s.integral_rad_s, S(1));
}

// control_toolbox's CommandTest.conditionalIntegrationPIDTest, ported: an I
// loop (ki = 1, limits ±5, dt = 1 s) on the errors 1, 2, 3, 1, 2, −1, 0.
// kneectl's output includes the tick's own increment (control_toolbox's lags
// one tick), so the outputs differ by that lag; what both must do is reach
// the limit and hold it while the error pushes outward, then unwind at once
// when the error turns. The all-or-nothing rule stopped at 3, then 4, below
// the limit of 5 (issue 20).
TYPED_TEST(PidOptions, ConditionalIntegrationReachesTheLimitAsControlToolboxDoes) {
  using S = TypeParam;
  PidConfig<S> c{{S(0), S(1), S(0)}, S(-5), S(5)};
  c.anti_windup = AntiWindup::conditional_integration;
  const Pid<S> pid(c);
  PidState<S> s{};
  const S errors[] = {S(1), S(2), S(3), S(1), S(2), S(-1), S(0)};
  const S outputs[] = {S(1), S(3), S(5), S(5), S(5), S(4), S(4)};
  for (std::size_t k = 0; k < std::size(errors); ++k) {
    const auto t = pid.update(s, errors[k], S(0), S(1));
    EXPECT_EQ(t.output, outputs[k]) << "step " << k;
    EXPECT_EQ(t.unclamped, outputs[k]) << "step " << k;  // the integrator itself stops at the limit
    EXPECT_EQ(s.integral_rad_s, outputs[k]) << "step " << k;
  }
  // The same from below.
  PidState<S> n{};
  for (const S e : errors) static_cast<void>(pid.update(n, -e, S(0), S(1)));
  EXPECT_EQ(n.integral_rad_s, S(-4));
}

// ---- back-calculation ---------------------------------------------------------

TYPED_TEST(PidOptions, BackCalculationStepIsTheDerivedFormula) {
  using S = TypeParam;
  PidConfig<S> c = fes_config<S>();
  c.anti_windup = AntiWindup::back_calculation;
  c.tracking_time_constant_s = S(0.5);
  const Pid<S> pid(c);
  PidState<S> s{S(2)};
  const S e = S(0.4), d = S(0.3);
  const auto t = pid.update(s, e, d, kDt<S>);
  // The output still uses this tick's plain increment …
  const S integral = S(2) + e * kDt<S>;
  EXPECT_EQ(t.unclamped, c.gains.kp * e + c.gains.ki * integral + c.gains.kd * d);
  EXPECT_EQ(t.output, S(1));
  // … and the state gets dI = (u_sat − u_unsat)·dt / (ki·T_t) on top (rad·s).
  const S expected = integral + (t.output - t.unclamped) * kDt<S> / (c.gains.ki * S(0.5));
  EXPECT_NEAR(s.integral_rad_s, expected, kTol<S> * S(4));
  // Unsaturated ticks are untouched.
  PidState<S> u{};
  const auto inside = pid.update(u, S(0.01), S(0), kDt<S>);
  EXPECT_EQ(inside.output, inside.unclamped);
  EXPECT_EQ(u.integral_rad_s, S(0.01) * kDt<S>);
}

TYPED_TEST(PidOptions, BackCalculationSettlesAtKiTtEBeyondTheLimit) {
  using S = TypeParam;
  // A PI loop held saturated by a constant error: the integral term settles
  // where u_unsat − u_max = ki·T_t·e (d/dt of ki·I is then 0), instead of
  // growing by ki·e every second.
  PidConfig<S> c{{S(0.5), S(2), S(0)}, S(-1), S(1)};
  c.anti_windup = AntiWindup::back_calculation;
  c.tracking_time_constant_s = S(0.2);
  const Pid<S> pid(c);
  PidState<S> s{};
  const S e = S(1);
  kneectl::PidTerms<S> t{};
  for (int k = 0; k < 3000; ++k) t = pid.update(s, e, S(0), kDt<S>);  // 30 s
  EXPECT_EQ(t.output, S(1));
  EXPECT_NEAR(t.unclamped - S(1), c.gains.ki * S(0.2) * e, S(1e-3));
  // Without: 30 s of e = 1 is ki·30 = 60 of integral term.
  const Pid<S> plain(PidConfig<S>{{S(0.5), S(2), S(0)}, S(-1), S(1)});
  PidState<S> p{};
  for (int k = 0; k < 3000; ++k) t = plain.update(p, e, S(0), kDt<S>);
  EXPECT_GT(t.unclamped, S(50));
}

TEST(PidTrackingTimeConstant, DefaultRuleAndUnits) {
  // √(kd/ki): (N·m·s/rad)/(N·m/(rad·s)) = s², so seconds; kp/ki is seconds too.
  PidConfig<double> motor{{231.17, 454.32, 45.39}};
  EXPECT_NEAR(Pid<double>(motor).tracking_time_constant_s(0.01), std::sqrt(45.39 / 454.32), 1e-15);
  EXPECT_NEAR(Pid<double>(motor).tracking_time_constant_s(0.01), 0.3161, 1e-4);
  EXPECT_NEAR(Pid<double>(fes_config<double>()).tracking_time_constant_s(0.01), 1.1897, 1e-4);
  EXPECT_NEAR(Pid<double>(PidConfig<double>{{2.0, 4.0, 0.0}}).tracking_time_constant_s(0.01), 0.5, 1e-15);
  EXPECT_EQ(Pid<double>(PidConfig<double>{{0.0, 4.0, 0.0}}).tracking_time_constant_s(0.01), 0.01);  // pure I: one tick
  motor.tracking_time_constant_s = 0.7;  // configured wins
  EXPECT_EQ(Pid<double>(motor).tracking_time_constant_s(0.01), 0.7);
  motor.tracking_time_constant_s = 0.001;  // but never below one tick
  EXPECT_EQ(Pid<double>(motor).tracking_time_constant_s(0.01), 0.01);
}

TYPED_TEST(PidOptions, TheLibmFreeSquareRootMatchesStdSqrt) {
  using S = TypeParam;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-30.0, 30.0);
  for (int i = 0; i < 10000; ++i) {
    const S x = static_cast<S>(std::pow(10.0, exponent(rng)));
    const S r = kneectl::detail::sqrt_positive(x);
    EXPECT_NEAR(r, std::sqrt(x), S(2) * std::numeric_limits<S>::epsilon() * std::sqrt(x)) << x;
  }
  EXPECT_EQ(kneectl::detail::sqrt_positive(S(4)), S(2));
  const S big = std::numeric_limits<S>::max(), tiny = std::numeric_limits<S>::denorm_min();
  EXPECT_NEAR(kneectl::detail::sqrt_positive(big), std::sqrt(big), S(2) * std::numeric_limits<S>::epsilon() * std::sqrt(big));
  EXPECT_NEAR(kneectl::detail::sqrt_positive(tiny), std::sqrt(tiny), S(2) * std::numeric_limits<S>::epsilon() * std::sqrt(tiny));
  EXPECT_EQ(kneectl::detail::sqrt_positive(kInf<S>), kInf<S>);  // returned, not looped on
  EXPECT_EQ(kneectl::detail::sqrt_positive(S(0)), S(0));
  EXPECT_TRUE(std::isnan(kneectl::detail::sqrt_positive(std::numeric_limits<S>::quiet_NaN())));
  // kd/ki overflowing to inf: no tracking (T_t = inf), not a hang.
  PidConfig<S> c{{S(1), std::numeric_limits<S>::denorm_min(), std::numeric_limits<S>::max()}};
  EXPECT_EQ(Pid<S>(c).tracking_time_constant_s(kDt<S>), kInf<S>);
}

TEST(PidTrackingTimeConstant, ZeroKiDisablesTracking) {
  PidConfig<double> c{{2.0, 0.0, 0.0}, -1.0, 1.0};
  c.anti_windup = AntiWindup::back_calculation;
  const Pid<double> pid(c);
  PidState<double> s{};
  const auto t = pid.update(s, 5.0, 0.0, 0.01);
  EXPECT_EQ(t.output, 1.0);
  EXPECT_EQ(s.integral_rad_s, 0.05);  // plain integration, no division by ki = 0
}

// ---- integral clamp and the finite guard -----------------------------------

TYPED_TEST(PidOptions, IntegralClampBoundsTheTermAndTheState) {
  using S = TypeParam;
  PidConfig<S> c{{S(0), S(0.65), S(0)}};
  c.integral_min = S(-0.2);
  c.integral_max = S(0.5);
  const Pid<S> pid(c);
  PidState<S> s{};
  kneectl::PidTerms<S> t{};
  for (int k = 0; k < 10000; ++k) t = pid.update(s, S(1), S(0), kDt<S>);  // 100 s: 65 unclamped
  EXPECT_NEAR(t.integral, S(0.5), S(0.5) * kTol<S>);
  EXPECT_NEAR(c.gains.ki * s.integral_rad_s, S(0.5), S(0.5) * kTol<S>);
  // Leaves the limit as soon as the error turns (no stored excess to unwind).
  t = pid.update(s, S(-1), S(0), kDt<S>);
  EXPECT_LT(t.integral, S(0.5) - S(0.5) * S(0.01));
  for (int k = 0; k < 10000; ++k) t = pid.update(s, S(-1), S(0), kDt<S>);
  EXPECT_NEAR(t.integral, S(-0.2), S(0.2) * kTol<S>);
  // Without the clamp the same 100 s give 65.
  const Pid<S> plain(PidConfig<S>{{S(0), S(0.65), S(0)}});
  PidState<S> p{};
  for (int k = 0; k < 10000; ++k) t = plain.update(p, S(1), S(0), kDt<S>);
  EXPECT_GT(t.integral, S(60));
}

TEST(PidIntegral, NonFiniteCandidateKeepsTheLastFiniteValue) {
  const Pid<double> pid(PidConfig<double>{{0.0, 1.0, 0.0}});
  PidState<double> s{std::numeric_limits<double>::max()};
  static_cast<void>(pid.update(s, 1e300, 0.0, 1e10));  // max + 1e310 overflows
  EXPECT_EQ(s.integral_rad_s, std::numeric_limits<double>::max());
  s.integral_rad_s = std::numeric_limits<double>::quiet_NaN();  // a corrupt restored state
  static_cast<void>(pid.update(s, 0.1, 0.0, 0.01));
  EXPECT_EQ(s.integral_rad_s, 0.0);
  // Back-calculation against an infinite unclamped output: an infinite correction.
  PidConfig<double> c{{1.0, 1.0, 1.0}, -1.0, 1.0};
  c.anti_windup = AntiWindup::back_calculation;
  PidState<double> b{0.25};
  const auto t = Pid<double>(c).update(b, 0.0, std::numeric_limits<double>::infinity(), 0.01);
  EXPECT_EQ(t.output, 1.0);
  EXPECT_EQ(b.integral_rad_s, 0.25);
}

// ---- derivative filter and derivative on measurement ---------------------

TYPED_TEST(PidOptions, DerivativeFilterStepResponseMatchesBackwardEuler) {
  using S = TypeParam;
  PidConfig<S> c = fes_config<S>();
  c.derivative_filter_tau_s = S(0.05);
  const Pid<S> pid(c);
  PidState<S> s{};
  // τ ẏ + y = x, backward Euler: y_k = (τ y_{k−1} + dt x_k)/(τ + dt); for a
  // unit step from rest, y_k = 1 − (τ/(τ + dt))^(k+1).
  const double pole = 0.05 / (0.05 + 0.01);
  for (int k = 0; k < 100; ++k) {
    const S y = pid.derivative_rate(s, S(1), S(0), kDt<S>);
    const double expected = 1.0 - std::pow(pole, k + 1);
    const double tol = std::is_same_v<S, float> ? 2e-6 : 1e-14;
    EXPECT_NEAR(static_cast<double>(y), expected, tol) << k;
  }
  // Unfiltered, the first tick passes the whole step.
  PidState<S> raw{};
  EXPECT_EQ(Pid<S>(fes_config<S>()).derivative_rate(raw, S(1), S(0), kDt<S>), S(1));
}

TYPED_TEST(PidOptions, DerivativeOnMeasurementUsesMinusTheMeasurementRate) {
  using S = TypeParam;
  PidConfig<S> c = fes_config<S>();
  c.derivative_on = DerivativeOn::measurement;
  const Pid<S> pid(c);
  PidState<S> s{};
  EXPECT_EQ(pid.derivative_rate(s, S(7), S(0.25), kDt<S>), S(-0.25));
  EXPECT_EQ(s.rate_rad_s, S(-0.25));
}

// Controller: the FES loop on a ramp with the knee not moving. de/dt is then
// dr/dt = 60°/5 s = 0.209 rad/s from tick 1 on; −dθ/dt is 0.
std::vector<double> ramp_start_u(DerivativeOn on) {
  kneectl::ControllerConfig<double> cfg{};
  cfg.fes_pid.derivative_on = on;
  kneectl::HybridController<double> ctrl(cfg);
  std::vector<double> u;
  for (int k = 0; k < 10; ++k) u.push_back(ctrl.tick(0.0).u_fes);
  return u;
}

TEST(ControllerPidOptions, DerivativeOnMeasurementHasNoKickAtTheRampStart) {
  const kneectl::ControllerConfig<double> cfg{};
  const auto& g = cfg.fes_pid.gains;
  const double slope = cfg.reference.target_rad / cfg.reference.ramp_s;
  const std::vector<double> on_measurement = ramp_start_u(DerivativeOn::measurement);
  const std::vector<double> on_error = ramp_start_u(DerivativeOn::error);
  double integral = 0.0;
  for (std::size_t k = 0; k < on_measurement.size(); ++k) {
    const double e = kneectl::reference_rad(cfg.reference, static_cast<double>(k) / 100.0);
    integral += e * 0.01;
    EXPECT_NEAR(on_measurement[k], g.kp * e + g.ki * integral, 1e-12) << k;  // P + I only
    if (k > 0) {
      EXPECT_NEAR(on_error[k] - on_measurement[k], g.kd * slope, 1e-9) << k;  // the kick
    }
  }
}

// Scripted switches as in pid_test.cpp: dwell 2 ticks, period 4, threshold 0.5.
kneectl::ControllerConfig<double> switching_config() {
  kneectl::ControllerConfig<double> c{};
  c.scheduler.dwell_ticks = 2;
  c.scheduler.period_ticks = 4;
  c.scheduler.fatigue_threshold = 0.5;
  c.reference.ramp_s = 0.0;
  // Scripted angles jump faster than a knee moves; these tests are about the
  // loops, so the supervisor's speed, step and torque limits stand aside.
  c.safety.max_speed_rad_s = 1e3;
  c.safety.max_step_rad = 1e3;
  c.safety.max_torque_Nm = 1e3;
  return c;
}

TEST(ControllerPidOptions, TheMotorFilterRunsWhileTheMotorIsInactiveSoTheSwitchDoesNotKick) {
  auto cfg = switching_config();
  const double tau = 0.05, dt = 0.01;
  cfg.motor_pid.derivative_filter_tau_s = tau;
  cfg.fes_pid.derivative_filter_tau_s = tau;
  kneectl::HybridController<double> ctrl(cfg);
  const std::vector<double> thetas{0.10, 0.30, 0.35, 0.40};
  std::vector<kneectl::Command<double>> cmds;
  for (std::size_t k = 0; k < thetas.size(); ++k) cmds.push_back(ctrl.tick(thetas[k], k < 2 ? 1.0 : 0.1));
  ASSERT_EQ(cmds[1].mode, kneectl::Mode::fes);
  ASSERT_EQ(cmds[2].mode, kneectl::Mode::motor);

  // The shared raw rate, filtered from tick 0 whatever the mode.
  const double a = dt / (tau + dt);
  double y = 0.0, previous_e = 0.0;
  std::vector<double> filtered;
  for (std::size_t k = 0; k < thetas.size(); ++k) {
    const double e = cfg.reference.target_rad - thetas[k];
    const double raw = k == 0 ? 0.0 : (e - previous_e) / dt;
    y += a * (raw - y);
    filtered.push_back(y);
    previous_e = e;
  }
  const auto& g = cfg.motor_pid.gains;
  const double e2 = cfg.reference.target_rad - thetas[2];
  EXPECT_NEAR(cmds[2].motor_torque_Nm, g.kp * e2 + g.ki * e2 * dt + g.kd * filtered[2], 1e-9);
  EXPECT_NEAR(ctrl.state().motor_pid.rate_rad_s, filtered[3], 1e-12);
  EXPECT_NEAR(ctrl.state().fes_pid.rate_rad_s, filtered[3], 1e-12);
  // A filter started at the switch would have given only a·raw_2 there: a different torque.
  const double restarted = g.kp * e2 + g.ki * e2 * dt + g.kd * a * (e2 - (cfg.reference.target_rad - thetas[1])) / dt;
  EXPECT_GT(std::fabs(cmds[2].motor_torque_Nm - restarted), 1.0);
}

// ---- applied (downstream) output limits --------------------------------------

TEST(PidAppliedLimits, TheClampAndTheAntiWindupSeeTheAppliedWindow) {
  // Motor loop, unbounded in its config (paper mode); a supervisor caps 40 N·m.
  PidConfig<double> c{{231.17, 454.32, 45.39}};
  c.anti_windup = AntiWindup::conditional_integration;
  const Pid<double> pid(c);
  const PidOutputLimits<double> cap{-40.0, 40.0};
  PidState<double> s{};
  for (int k = 0; k < 100; ++k) EXPECT_EQ(pid.update(s, 0.5, 0.0, 0.01, cap).output, 40.0);
  EXPECT_EQ(s.integral_rad_s, 0.0);  // P alone (115.6 N·m) is past the cap: frozen
  // The plain overload only knows the config's (infinite) limits: no saturation, integrates.
  PidState<double> p{};
  for (int k = 0; k < 100; ++k) static_cast<void>(pid.update(p, 0.5, 0.0, 0.01));
  EXPECT_NEAR(p.integral_rad_s, 0.5, 1e-12);
  // The window intersects the config's limits, and a NaN bound is no bound.
  PidConfig<double> fes = fes_config<double>();
  const Pid<double> f(fes);
  PidState<double> q{};
  EXPECT_EQ(f.update(q, 5.0, 0.0, 0.01, {-10.0, 0.4}).output, 0.4);
  EXPECT_EQ(f.update(q, 5.0, 0.0, 0.01, {0.0, std::numeric_limits<double>::quiet_NaN()}).output, 1.0);
  EXPECT_EQ(f.update(q, -5.0, 0.0, 0.01, {0.2, 10.0}).output, 0.2);
  // Back-calculation tracks the applied window (a rate limit: ±0.5 N·m around 10 N·m).
  c.anti_windup = AntiWindup::back_calculation;
  const Pid<double> bc(c);
  PidState<double> b{};
  const auto t = bc.update(b, 0.5, 0.0, 0.01, {9.5, 10.5});
  EXPECT_EQ(t.output, 10.5);
  EXPECT_NEAR(b.integral_rad_s, 0.005 + (10.5 - t.unclamped) * 0.01 / (454.32 * std::sqrt(45.39 / 454.32)), 1e-12);
}

// ---- bumpless initialisation --------------------------------------------------

TYPED_TEST(PidOptions, InitialiseOutputMakesTheNextOutputTheTarget) {
  using S = TypeParam;
  const Pid<S> pid(fes_config<S>());
  PidState<S> s{S(25)};  // wound up
  const S e = S(-0.1), d = S(0.3);
  pid.initialise_output(s, S(0.3), e, d, kDt<S>);
  EXPECT_NEAR(pid.update(s, e, d, kDt<S>).output, S(0.3), S(10) * kTol<S>);
  // A target outside the output limits is clamped to them first.
  pid.initialise_output(s, S(4), e, d, kDt<S>);
  EXPECT_NEAR(pid.update(s, e, d, kDt<S>).unclamped, S(1), S(10) * kTol<S>);
  // Non-finite arguments leave the state alone; ki = 0 zeroes it.
  const S before = s.integral_rad_s;
  pid.initialise_output(s, std::numeric_limits<S>::quiet_NaN(), e, d, kDt<S>);
  EXPECT_EQ(s.integral_rad_s, before);
  const Pid<S> pd(PidConfig<S>{{S(1), S(0), S(1)}});
  pd.initialise_output(s, S(0.3), e, d, kDt<S>);
  EXPECT_EQ(s.integral_rad_s, S(0));
}

TEST(PidInitialise, TheIntegralClampLimitsTheInitialisedTerm) {
  PidConfig<double> c = fes_config<double>();
  c.integral_max = 0.2;
  const Pid<double> pid(c);
  PidState<double> s{};
  pid.initialise_output(s, 0.9, 0.0, 0.0, 0.01);  // would need an integral term of 0.9
  EXPECT_NEAR(pid.update(s, 0.0, 0.0, 0.01).output, 0.2, 1e-12);
}

// ---- validation --------------------------------------------------------------

TEST(PidValidate, RejectsBadOptionValues) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const auto field = [](PidConfig<double> c) { return std::string(c.validate().ok() ? "" : c.validate().field); };
  PidConfig<double> c = fes_config<double>();
  EXPECT_EQ(field(c), "");
  c.anti_windup = AntiWindup::back_calculation;
  c.tracking_time_constant_s = 0.3;
  c.integral_min = -0.1;
  c.integral_max = 0.8;
  c.derivative_filter_tau_s = 0.02;
  c.derivative_on = DerivativeOn::measurement;
  EXPECT_EQ(field(c), "");
  const PidConfig<double> good = c;

  c = good; c.derivative_filter_tau_s = -0.01; EXPECT_EQ(field(c), "derivative_filter_tau_s");
  c = good; c.derivative_filter_tau_s = nan; EXPECT_EQ(field(c), "derivative_filter_tau_s");
  c = good; c.derivative_filter_tau_s = inf; EXPECT_EQ(field(c), "derivative_filter_tau_s");
  c = good; c.tracking_time_constant_s = -1.0; EXPECT_EQ(field(c), "tracking_time_constant_s");
  c = good; c.tracking_time_constant_s = inf; EXPECT_EQ(field(c), "tracking_time_constant_s");
  c = good; c.tracking_time_constant_s = nan; EXPECT_EQ(field(c), "tracking_time_constant_s");
  c = good; c.integral_min = 0.5; c.integral_max = 0.2; EXPECT_EQ(field(c), "integral_min");  // min > max
  c = good; c.integral_min = nan; EXPECT_EQ(field(c), "integral_min");
  c = good; c.integral_max = nan; EXPECT_EQ(field(c), "integral_max");
  c = good; c.integral_max = -0.1; EXPECT_EQ(field(c), "integral_max");  // 0 (the reset value) outside
  c = good; c.integral_min = -inf; c.integral_max = inf; EXPECT_EQ(field(c), "");
  c = good; c.anti_windup = static_cast<AntiWindup>(7); EXPECT_EQ(field(c), "anti_windup");
  c = good; c.derivative_on = static_cast<DerivativeOn>(7); EXPECT_EQ(field(c), "derivative_on");
  PidConfig<float> f{};
  f.derivative_filter_tau_s = -1.0f;
  EXPECT_STREQ(f.validate().field, "derivative_filter_tau_s");
  // The controller passes the PID's verdict on.
  kneectl::ControllerConfig<double> cc{};
  cc.motor_pid.integral_min = 1.0;
  EXPECT_STREQ(cc.validate().field, "integral_min");
}

// ---- closed loop: the stuck sensor under fes_only ---------------------

struct StuckSensorRun {
  double integral_end_of_stuck_rad_s = 0.0;    // FES ∫e dt after the last stuck tick
  double full_current_after_recovery_s = 0.0;  // ticks with u = 1 after the recovery tick, as seconds
  double settle_after_recovery_s = -1.0;       // from recovery to the last |e| > 2°
  double max_u_after_settling = 0.0;
};

// The FES loop alone (fes_only) on the paper knee; the angle sensor reads 0
// from 10 s to 40 s (the knee is at 60°, so e = 60° for 30 s: 31.4 rad·s),
// then the true angle again. Plant: RK4, 10 substeps, as knee_sim.
template <typename Scalar>
StuckSensorRun stuck_sensor(kneectl::PidConfig<Scalar> fes_pid, double duration_s) {
  kneectl::ControllerConfig<Scalar> cfg{};
  cfg.scheduler.type = kneectl::SchedulerType::fes_only;
  cfg.fes_pid = fes_pid;
  // Under the stuck sensor the knee is driven to its extension end stop, past
  // the supervisor's range; the sensor's return is a jump. The supervisor
  // would latch a fault on either (safety_test.cpp); here the PID's recovery
  // is the point, so its range, step and speed checks stand aside. Since
  // issue 20 validate() refuses a supervisor set this wide (the speed bound
  // is 2000°/s, and the sensor's return is 6000°/s), so the controller is
  // built outside its precondition on purpose: this measures the PID alone.
  cfg.safety.max_step_rad = Scalar(10);
  cfg.safety.max_speed_rad_s = Scalar(1000);
  cfg.safety.theta_max_rad = Scalar(3);
  EXPECT_STREQ(cfg.validate().field, "max_speed_rad_s");
  kneectl::HybridController<Scalar> ctrl(cfg);
  const kneectl::KneePlant<Scalar> plant(kneectl::PlantParams<Scalar>{});
  auto x = kneectl::make_plant_state(Scalar(0), Scalar(0), Scalar(0), Scalar(1));
  const kneectl::Rk4Stepper<Scalar> stepper{10};
  const std::uint64_t stuck_from = 1000, recovered = 4000;
  const auto last = static_cast<std::uint64_t>(duration_s * 100.0);
  StuckSensorRun r;
  std::uint64_t last_outside = recovered;
  std::vector<double> u_after;
  for (std::uint64_t k = 0; k <= last; ++k) {
    const Scalar theta = x[kneectl::state_index::theta];
    const bool stuck = k >= stuck_from && k < recovered;
    const auto cmd = ctrl.tick(stuck ? Scalar(0) : theta);
    if (k + 1 == recovered) r.integral_end_of_stuck_rad_s = static_cast<double>(ctrl.state().fes_pid.integral_rad_s);
    if (k > recovered) {
      if (cmd.u_fes >= Scalar(1)) r.full_current_after_recovery_s += 0.01;
      if (std::fabs(static_cast<double>(cmd.error_rad)) > 2.0 * std::numbers::pi / 180.0) last_outside = k;
      u_after.push_back(static_cast<double>(cmd.u_fes));
    }
    EXPECT_TRUE(stepper.advance(plant, x, {cmd.motor_torque_Nm, cmd.u_fes}, Scalar(0.01)));
  }
  if (last_outside < last) {
    r.settle_after_recovery_s = static_cast<double>(last_outside - recovered) / 100.0;
    for (std::size_t i = last_outside - recovered; i < u_after.size(); ++i)
      r.max_u_after_settling = std::max(r.max_u_after_settling, u_after[i]);
  }
  return r;
}

void report(const char* name, const StuckSensorRun& r) {
  std::printf("[ stuck sensor ] %-24s integral at the end of the stuck window %7.3f rad·s, u = 1 for %6.2f s after recovery, "
              "settled (|e| <= 2°) %6.2f s after recovery\n",
              name, r.integral_end_of_stuck_rad_s, r.full_current_after_recovery_s, r.settle_after_recovery_s);
}

TEST(StuckSensorFesOnly, WithoutAntiWindupTheIntegratorWindsUpAndFullCurrentPersists) {
  const StuckSensorRun r = stuck_sensor<double>(fes_config<double>(), 400.0);
  report("none", r);
  EXPECT_NEAR(r.integral_end_of_stuck_rad_s, 31.4 + 0.1, 0.1);  // the 31.4 rad·s, plus the ramp's
  // u = 1 for the rest of the run: above the target until the fatigued
  // muscle lets the knee sag, then below it with the integrator still growing.
  EXPECT_GT(r.full_current_after_recovery_s, 296.0);
  EXPECT_LT(r.settle_after_recovery_s, 0.0);  // never back within 2°
}

// The paper's FES loop with one anti-windup scheme through a 200 s run with
// the stuck window, reported under the scheme's name.
StuckSensorRun stuck_sensor_with(AntiWindup anti_windup, const char* name) {
  PidConfig<double> c = fes_config<double>();
  c.anti_windup = anti_windup;
  const StuckSensorRun r = stuck_sensor<double>(c, 200.0);
  report(name, r);
  return r;
}

// Recovering in seconds: no full current once the sensor is back, within 2°
// of the target in under 10 s, and at most half the current from then on.
void expect_recovers_in_seconds(const StuckSensorRun& r) {
  EXPECT_EQ(r.full_current_after_recovery_s, 0.0);
  EXPECT_GE(r.settle_after_recovery_s, 0.0);
  EXPECT_LT(r.settle_after_recovery_s, 10.0);
  EXPECT_LT(r.max_u_after_settling, 0.5);
}

TEST(StuckSensorFesOnly, ConditionalIntegrationRecoversInSeconds) {
  const StuckSensorRun r = stuck_sensor_with(AntiWindup::conditional_integration, "conditional_integration");
  EXPECT_LT(r.integral_end_of_stuck_rad_s, 0.3);
  expect_recovers_in_seconds(r);
}

TEST(StuckSensorFesOnly, BackCalculationRecoversInSeconds) {
  // T_t by the default rule: 1.19 s.
  const StuckSensorRun r = stuck_sensor_with(AntiWindup::back_calculation, "back_calculation");
  EXPECT_LT(std::fabs(r.integral_end_of_stuck_rad_s), 0.5);
  expect_recovers_in_seconds(r);
}

TEST(StuckSensorFesOnly, IntegralClampAloneBoundsTheWindUp) {
  PidConfig<double> c = fes_config<double>();
  c.integral_max = 1.0;  // the integral term may hold at most full stimulation
  const StuckSensorRun r = stuck_sensor<double>(c, 200.0);
  report("integral_max = 1", r);
  EXPECT_LT(0.65 * r.integral_end_of_stuck_rad_s, 1.0 + 1e-12);
  EXPECT_GE(r.settle_after_recovery_s, 0.0);
  EXPECT_LT(r.settle_after_recovery_s, 20.0);
}

TEST(StuckSensorFesOnly, FloatBehavesAsDouble) {
  PidConfig<float> c = fes_config<float>();
  c.anti_windup = AntiWindup::conditional_integration;
  const StuckSensorRun r = stuck_sensor<float>(c, 200.0);
  report("conditional (float)", r);
  EXPECT_GE(r.settle_after_recovery_s, 0.0);
  EXPECT_LT(r.settle_after_recovery_s, 10.0);
}

}  // namespace
