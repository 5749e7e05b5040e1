// Hand-over strategies and feed-forward (issue 12, handover.hpp): the inverse
// muscle model with known numbers, and the blend's timeline on a controller
// fed a constant angle, in float and double. The paper run with the default
// (instant) is the answer-file test in tests/regression.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "kneectl/controller.hpp"

#include "scalar_test_support.hpp"

namespace kneectl {
namespace {

template <typename Scalar>
class Handover : public ::testing::Test {};
TYPED_TEST_SUITE(Handover, kneectl::test::Scalars);

template <typename Scalar>
Scalar tol(double rel, double value) {
  const double eps = sizeof(Scalar) == 4 ? 2e-5 : 1e-12;
  return static_cast<Scalar>(std::max(rel, eps) * std::abs(value) + eps);
}

// Known numbers at θ = 60° (φ = π/6) with the paper plant: eq 3's curve is
// c2 φ² + c1 φ + c0 = 203.4467 N·m; G − d1 (φ − φ0) = 13.5542 + 1.3528.
TYPED_TEST(Handover, InverseMuscleModelAndHoldingTorqueKnownNumbers) {
  using S = TypeParam;
  const PlantParams<S> p{};
  const S theta = std::numbers::pi_v<S> / S(3);
  EXPECT_NEAR(muscle_torque_per_activation(p, theta, S(0)), S(203.44670848), tol<S>(1e-7, 203.45));
  // φ̇ = −θ̇: extending at 1 rad/s loses 10 % (c3 = 0.1 s/rad).
  EXPECT_NEAR(muscle_torque_per_activation(p, theta, S(1)), S(0.9 * 203.44670848), tol<S>(1e-7, 183.1));
  // The motor's 14.9 N·m as activation at μ̂ = 0.9: 14.9 / (203.4467 · 0.9).
  EXPECT_NEAR(activation_for_torque(p, S(14.9), theta, S(0), S(0.9)), S(0.08137539), tol<S>(1e-6, 0.0814));
  EXPECT_EQ(activation_for_torque(p, S(14.9), theta, S(0), S(1e-9)), S(0));  // no muscle left: no answer
  EXPECT_NEAR(holding_torque_Nm(p, theta), S(14.90696604), tol<S>(1e-6, 14.9));
}

template <typename Scalar>
ControllerConfig<Scalar> blend_config() {
  ControllerConfig<Scalar> c{};
  c.reference.ramp_s = Scalar(0);  // a step to target_rad
  c.reference.target_rad = Scalar(0.5);
  c.scheduler.dwell_ticks = 100;  // stage = 200 ticks: FES 0–99, motor from 100 (threshold 1), boundary 200
  c.scheduler.period_ticks = 100;
  c.scheduler.fatigue_threshold = Scalar(1);
  c.handover.type = HandoverType::blend;
  c.handover.preactivate_s = Scalar(0.2);  // 20 ticks
  c.handover.fade_s = Scalar(0.3);         // 30 ticks
  return c;
}

// N·m per unit u and the muscle's estimated torque, as the controller sees them before a tick at θ̇ = 0.
template <typename Scalar>
struct Seen {
  Scalar per_u_Nm;
  Scalar muscle_Nm;
};
template <typename Scalar>
Seen<Scalar> seen(const HybridController<Scalar>& c, Scalar theta) {
  const Scalar per_u = muscle_torque_per_activation(c.config().model, theta, Scalar(0)) * c.state().observer.fatigue();
  return {per_u, per_u * c.state().observer.activation};
}

TYPED_TEST(Handover, BlendTimelineAroundBothSwitches) {
  using S = TypeParam;
  const ControllerConfig<S> cfg = blend_config<S>();
  ASSERT_TRUE(cfg.validate().ok());
  HybridController<S> ctrl(cfg);
  const S theta = S(0.45), e = S(0.05);
  const S kp = cfg.motor_pid.gains.kp, ki = cfg.motor_pid.gains.ki;
  Command<S> cmd{};
  for (int k = 0; k < 100; ++k) {
    cmd = ctrl.tick(theta);
    ASSERT_EQ(cmd.mode, Mode::fes) << k;
    ASSERT_EQ(cmd.status & status::handover, 0u) << k;
    ASSERT_EQ(cmd.motor_torque_Nm, S(0)) << k;
  }
  const S u_last = cmd.u_fes;
  ASSERT_GT(u_last, S(0));

  // FES→motor at tick 100: the motor PID starts from the estimated FES
  // torque (its output kp e + ki I = τ̂_ke, ė = 0), so the motor's command,
  // that output minus what the muscle still gives, starts at 0.
  const Seen<S> at100 = seen(ctrl, theta);
  cmd = ctrl.tick(theta);
  ASSERT_EQ(cmd.mode, Mode::motor);
  EXPECT_NE(cmd.status & status::mode_changed, 0u);
  EXPECT_NE(cmd.status & status::handover, 0u);
  EXPECT_NEAR(kp * e + ki * ctrl.state().motor_pid.integral_rad_s, at100.muscle_Nm, tol<S>(1e-9, 20.0));
  EXPECT_NEAR(cmd.motor_torque_Nm, S(0), tol<S>(1e-9, 20.0));
  EXPECT_EQ(cmd.u_fes, u_last);  // the stimulation fades from here: weight 1 at the switch
  // ... over fade_s: u at 100 + k is u_99 (30 − k)/30, 0 from 130 on.
  for (int k = 1; k <= 79; ++k) {
    cmd = ctrl.tick(theta);
    ASSERT_EQ(cmd.mode, Mode::motor) << k;
    const S expected = k <= 30 ? u_last * S(30 - k) / S(30) : S(0);
    ASSERT_NEAR(cmd.u_fes, expected, tol<S>(1e-6, u_last)) << k;
    ASSERT_EQ((cmd.status & status::handover) != 0, k <= 30) << k;
  }
  ASSERT_EQ(cmd.tick, 179u);
  const S motor_179 = cmd.motor_torque_Nm;
  EXPECT_EQ(cmd.u_fes, S(0));

  // Pre-activation from tick 180 = boundary − preactivate_s: the FES loop's
  // integrator starts from what both actuators give, through eq 3 inverted at
  // μ̂, and the motor gives the rest (bumpless).
  const Seen<S> at180 = seen(ctrl, theta);
  cmd = ctrl.tick(theta);
  EXPECT_EQ(cmd.mode, Mode::motor);  // PDT still gives the motor the authority
  EXPECT_NE(cmd.status & status::handover, 0u);
  EXPECT_NEAR(cmd.u_fes, (motor_179 + at180.muscle_Nm) / at180.per_u_Nm, tol<S>(1e-6, 0.1));
  EXPECT_NEAR(cmd.motor_torque_Nm, motor_179, tol<S>(1e-6, 20.0));
  for (int k = 181; k < 200; ++k) {
    cmd = ctrl.tick(theta);
    ASSERT_EQ(cmd.mode, Mode::motor) << k;
    ASSERT_GT(cmd.u_fes, S(0)) << k;
  }

  // The boundary (tick 200): FES holds authority; the motor's share
  // u·(N·m per u) − τ̂_ke fades with weight (30 − k)/30 and is 0 from 230.
  for (int k = 0; k <= 40; ++k) {
    const Seen<S> before = seen(ctrl, theta);
    cmd = ctrl.tick(theta);
    ASSERT_EQ(cmd.mode, Mode::fes) << k;
    ASSERT_EQ((cmd.status & status::mode_changed) != 0, k == 0) << k;
    const S share = cmd.u_fes * before.per_u_Nm - before.muscle_Nm;
    const S expected = k <= 30 ? S(30 - k) / S(30) * share : S(0);
    ASSERT_NEAR(cmd.motor_torque_Nm, expected, tol<S>(1e-6, 20.0)) << k;
    ASSERT_EQ((cmd.status & status::handover) != 0, k <= 30) << k;
    if (k > 30) {
      ASSERT_EQ(cmd.motor_torque_Nm, S(0)) << k;
    }
  }
}

TYPED_TEST(Handover, FeedForwardGoesToBothLoops) {
  using S = TypeParam;
  const S r = std::numbers::pi_v<S> / S(3);
  ControllerConfig<S> c{};
  c.reference.ramp_s = S(0);
  c.reference.target_rad = r;
  c.handover.feedforward = true;
  // Motor: at e = 0 on the first tick the PID gives 0, so the torque is G − τ_p.
  c.scheduler.type = SchedulerType::robot_only;
  HybridController<S> motor(c);
  EXPECT_NEAR(motor.tick(r).motor_torque_Nm, S(14.90696604), tol<S>(1e-6, 14.9));
  // FES: the same torque through eq 3 inverted at μ̂ = 1.
  c.scheduler.type = SchedulerType::fes_only;
  HybridController<S> fes(c);
  EXPECT_NEAR(fes.tick(r).u_fes, S(14.90696604 / 203.44670848), tol<S>(1e-6, 0.07));
}

TYPED_TEST(Handover, DefaultIsInstantWithNoBlendBits) {
  using S = TypeParam;
  ControllerConfig<S> c = blend_config<S>();
  c.handover = HandoverConfig<S>{};
  HybridController<S> ctrl(c);
  for (int k = 0; k < 400; ++k) {
    const Command<S> cmd = ctrl.tick(S(0.45));
    ASSERT_EQ(cmd.status & status::handover, 0u) << k;
    if (cmd.mode == Mode::fes) {
      ASSERT_EQ(cmd.motor_torque_Nm, S(0)) << k;
    } else {
      ASSERT_EQ(cmd.u_fes, S(0)) << k;
    }
  }
}

TYPED_TEST(Handover, ValidateRejectsBadWindows) {
  using S = TypeParam;
  ControllerConfig<S> c = blend_config<S>();
  c.handover.fade_s = S(-1);
  EXPECT_FALSE(c.validate().ok());
  c.handover.fade_s = S(NAN);
  EXPECT_FALSE(c.validate().ok());
  c.handover.fade_s = S(0.3);
  c.handover.preactivate_s = S(61);
  EXPECT_FALSE(c.validate().ok());
}

}  // namespace
}  // namespace kneectl
