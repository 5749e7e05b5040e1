// The safety supervisor's second pass (issue 20), in float and double: each
// way around it that a review found has a test here that reproduces it and
// shows it now ends in a latched fault with 0 mA / 0 N·m in the tick the
// glitch arrives, or is refused at validation. docs/safety.md's hazard table
// names these tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "kneectl/closed_loop.hpp"
#include "kneectl/controller.hpp"

#include "scalar_test_support.hpp"

namespace {

using namespace kneectl::test;  // scalar_test_support.hpp
using kneectl::FaultCause, kneectl::SchedulerType, kneectl::SensorSample;
namespace status = kneectl::status;

template <typename Scalar>
kneectl::ControllerConfig<Scalar> held_at_half_radian(SchedulerType type) {
  kneectl::ControllerConfig<Scalar> c = config_for<Scalar>(type);
  c.reference.target_rad = Scalar(0.5);
  c.reference.ramp_s = Scalar(0);  // a constant target
  return c;
}

template <typename Scalar>
void expect_safe(const kneectl::Command<Scalar>& cmd, FaultCause cause) {
  EXPECT_EQ(cmd.fault, cause);
  EXPECT_TRUE(cmd.status & status::fault);
  EXPECT_EQ(cmd.current_mA, Scalar(0));
  EXPECT_EQ(cmd.u_fes, Scalar(0));
  EXPECT_EQ(cmd.motor_torque_Nm, Scalar(0));
}

template <typename Scalar>
class SafetySecondPass : public ::testing::Test {};
TYPED_TEST_SUITE(SafetySecondPass, kneectl::test::Scalars);

// ---- 1. a repeated counter hides a jump ------------------------------------------

TYPED_TEST(SafetySecondPass, RepeatedCounterWithAChangedAngleFaultsAtTheFirstGlitch) {
  using S = TypeParam;
  for (const SchedulerType type : {SchedulerType::robot_only, SchedulerType::fes_only}) {
    kneectl::HybridController<S> ctrl(held_at_half_radian<S>(type));
    std::uint32_t seq = 0;
    for (; seq < 50; ++seq) ASSERT_EQ(ctrl.tick(counted<S>(S(0.5), seq)).fault, FaultCause::none);
    // The review's stream: the same counter, θ alternating −0.40 and 1.65 rad.
    expect_safe(ctrl.tick(counted<S>(S(-0.40), seq - 1)), FaultCause::sample_inconsistent);
    for (int k = 0; k < 4; ++k) expect_safe(ctrl.tick(counted<S>(k % 2 ? S(-0.40) : S(1.65), seq - 1)),
                                            FaultCause::sample_inconsistent);
  }
}

TYPED_TEST(SafetySecondPass, InterleavedFreshAndGlitchedSamplesFaultAtTheFirstGlitch) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::robot_only));
  std::uint32_t seq = 0;
  for (; seq < 50; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  ASSERT_EQ(ctrl.tick(counted<S>(S(0.5), seq++)).fault, FaultCause::none);
  expect_safe(ctrl.tick(counted<S>(S(1.65), seq - 1)), FaultCause::sample_inconsistent);
  for (int k = 0; k < 1000; ++k) {  // fresh, glitch, fresh, ...: latched all along
    const auto cmd = k % 2 ? ctrl.tick(counted<S>(S(-0.40), seq - 1)) : ctrl.tick(counted<S>(S(0.5), seq++));
    ASSERT_EQ(cmd.motor_torque_Nm, S(0)) << k;
    ASSERT_EQ(cmd.fault, FaultCause::sample_inconsistent) << k;
  }
}

TYPED_TEST(SafetySecondPass, ARepeatWithTheSameAngleIsAcceptedAndDrivesAsTheFreshSample) {
  using S = TypeParam;
  // Two controllers: one sees a repeat of the same sample, the other the
  // fresh sample again with the counter advanced. Same θ, so same commands.
  auto c = held_at_half_radian<S>(SchedulerType::robot_only);
  kneectl::HybridController<S> repeated(c), fresh(c);
  for (std::uint32_t seq = 0; seq < 10; ++seq) {
    repeated.tick(counted<S>(S(0.45), seq));
    fresh.tick(counted<S>(S(0.45), seq));
  }
  const auto a = repeated.tick(counted<S>(S(0.45), 9));
  EXPECT_TRUE(a.status & status::sample_repeated);
  EXPECT_EQ(a.fault, FaultCause::none);
  EXPECT_EQ(a.error_rad, S(0.5) - S(0.45));
  // The repeat is no new information: the proportional and integral parts
  // see the last fresh θ, as the fresh controller does.
  const auto b = fresh.tick(counted<S>(S(0.45), 10));
  EXPECT_EQ(a.error_rad, b.error_rad);
}

TYPED_TEST(SafetySecondPass, AnAdvancingCounterWithTheSameJumpStillFaultsAsAJump) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::robot_only));
  std::uint32_t seq = 0;
  for (; seq < 50; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  expect_safe(ctrl.tick(counted<S>(S(-0.40), seq)), FaultCause::measurement_jump);
}

// ---- 3. counters that come and go -------------------------------------------------

TYPED_TEST(SafetySecondPass, ACounterThatVanishesFaults) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  for (std::uint32_t seq = 0; seq < 20; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  SensorSample<S> bare{};
  bare.theta_rad = S(0.5);
  expect_safe(ctrl.tick(bare), FaultCause::sample_inconsistent);
  // The review's toggle (counter frozen, has_sequence on and off) never gets a tick of current.
  for (int k = 0; k < 1000; ++k) {
    SensorSample<S> s = counted<S>(S(0.2), 19);
    s.has_sequence = k % 2 == 0;
    ASSERT_EQ(ctrl.tick(s).current_mA, S(0)) << k;
  }
}

TYPED_TEST(SafetySecondPass, BareSamplesFromTheStartNeedNoCounter) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  for (int k = 0; k < 100; ++k) ASSERT_EQ(ctrl.tick(S(0.5)).fault, FaultCause::none);
}

// ---- 4. over-reported missed ticks --------------------------------------------------

TYPED_TEST(SafetySecondPass, MissedTicksTheCounterDoesNotConfirmFault) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  std::uint32_t seq = 0;
  for (; seq < 20; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  // The review's claim: 5 missed ticks, but the sensor only advanced by one.
  expect_safe(ctrl.tick(counted<S>(S(0.5) + deg<S>(11), seq, 5)), FaultCause::sample_inconsistent);
}

TYPED_TEST(SafetySecondPass, MissedTicksTheCounterConfirmsAreAccepted) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  std::uint32_t seq = 0;
  for (; seq < 20; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  seq += 3;  // 3 missed ticks: the sensor ran on for 4 periods
  const auto cmd = ctrl.tick(counted<S>(S(0.5) + deg<S>(2), seq, 3));
  EXPECT_EQ(cmd.fault, FaultCause::none);
  EXPECT_TRUE(cmd.status & status::ticks_missed);
}

TYPED_TEST(SafetySecondPass, SimulatedMissedTicksAdvanceTheSensorCounter) {
  // The fault injector's sensor counts ticks, not reads, so an honest overrun
  // in simulation is not mistaken for a false claim.
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  ASSERT_EQ(ctrl.tick(counted<S>(S(0.5), 100)).fault, FaultCause::none);
  EXPECT_EQ(ctrl.tick(counted<S>(S(0.5), 103, 2)).fault, FaultCause::none);
}

// ---- 2. fault damping ------------------------------------------------------------------

TYPED_TEST(SafetySecondPass, FaultDampingAboveTheDiscreteLimitIsRefused) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  // 0.343 · J · rate = 0.343 · 0.769 · 100 = 26.39 N·m·s/rad for the paper knee.
  c.safety.fault_damping_Nm_s_rad = S(26.3);
  EXPECT_TRUE(c.validate().ok());
  c.safety.fault_damping_Nm_s_rad = S(26.5);
  EXPECT_STREQ(c.validate().field, "safety.fault_damping_Nm_s_rad");
  c.safety.fault_damping_Nm_s_rad = S(200);  // the review's value
  EXPECT_STREQ(c.validate().field, "safety.fault_damping_Nm_s_rad");
  c.safety.fault_damping_Nm_s_rad = S(20);
  c.model.shank.inertia_kgm2 = std::numeric_limits<S>::quiet_NaN();  // an unusable model: no damping
  EXPECT_STREQ(c.validate().field, "safety.fault_damping_Nm_s_rad");
  // A model J stated far above the patient's cannot unlock a large b: the
  // bound trusts at most 2 kg·m² (68.6 N·m·s/rad at 100 Hz).
  c.model.shank.inertia_kgm2 = S(6);
  c.safety.fault_damping_Nm_s_rad = S(68);
  EXPECT_TRUE(c.validate().ok());
  c.safety.fault_damping_Nm_s_rad = S(70);
  EXPECT_STREQ(c.validate().field, "safety.fault_damping_Nm_s_rad");
}

TYPED_TEST(SafetySecondPass, FaultDampingIgnoresSamplesThatFailACheckWhileFaulted) {
  using S = TypeParam;
  auto c = held_at_half_radian<S>(SchedulerType::robot_only);
  c.safety.fault_damping_Nm_s_rad = S(26);
  ASSERT_TRUE(c.validate().ok());
  kneectl::HybridController<S> ctrl(c);
  ctrl.tick(S(0.5));
  ctrl.emergency_stop();
  // The review's stream after an e-stop: ±9° a tick, under max_step but
  // 900°/s, far over max_speed. The damper would flip ±cap every tick.
  for (int k = 0; k < 50; ++k) {
    const auto cmd = ctrl.tick(S(0.5) + (k % 2 ? deg<S>(9) : S(0)));
    ASSERT_EQ(cmd.fault, FaultCause::emergency_stop);
    ASSERT_EQ(cmd.motor_torque_Nm, S(0)) << k;
  }
  // A faulted tick after missed ticks: the last torque was held m + 1
  // periods, which the damping bound does not cover, so no damping on it.
  kneectl::HybridController<S> late(c);
  late.tick(S(0.5));
  late.tick(S(0.5) + deg<S>(1));
  late.emergency_stop();
  ASSERT_NE(late.tick(S(0.5) + deg<S>(2)).motor_torque_Nm, S(0));  // 100°/s: damped
  SensorSample<S> after_overrun{};
  after_overrun.theta_rad = S(0.5) + deg<S>(3);
  after_overrun.missed_ticks = 2;
  EXPECT_EQ(late.tick(after_overrun).motor_torque_Nm, S(0));
}

TYPED_TEST(SafetySecondPass, ABareClearOfACountedSourceStillNeedsCounters) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  for (std::uint32_t seq = 0; seq < 10; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  ctrl.emergency_stop();
  ctrl.tick(counted<S>(S(0.5), 10));
  SensorSample<S> bare{};
  bare.theta_rad = S(0.5);
  ASSERT_EQ(ctrl.clear_fault(bare), FaultCause::none);
  expect_safe(ctrl.tick(bare), FaultCause::sample_inconsistent);  // the toggle attack again: refused
  // A counter after the bare clear starts a new baseline.
  kneectl::HybridController<S> again(held_at_half_radian<S>(SchedulerType::fes_only));
  for (std::uint32_t seq = 0; seq < 10; ++seq) again.tick(counted<S>(S(0.5), seq));
  again.emergency_stop();
  again.tick(counted<S>(S(0.5), 10));
  ASSERT_EQ(again.clear_fault(bare), FaultCause::none);
  EXPECT_EQ(again.tick(counted<S>(S(0.5), 900)).fault, FaultCause::none);
  EXPECT_EQ(again.tick(counted<S>(S(0.5), 901)).fault, FaultCause::none);
}

TYPED_TEST(SafetySecondPass, MissedTicksOnBareSamplesDoNotWidenTheChecks) {
  using S = TypeParam;
  // The review: claiming 5 missed ticks every tick let the knee move at
  // 1,146°/s unflagged. Without a counter nothing confirms the claim, so the
  // step is judged over one period.
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  ctrl.tick(S(0.5));
  SensorSample<S> s{};
  s.theta_rad = S(0.5) + deg<S>(1146.0 * 0.06);
  s.missed_ticks = 5;
  expect_safe(ctrl.tick(s), FaultCause::measurement_jump);
}

TYPED_TEST(SafetySecondPass, HonestOverrunsAreNotSkippedSamples) {
  using S = TypeParam;
  auto c = held_at_half_radian<S>(SchedulerType::fes_only);
  c.safety.max_missing_samples = 2;  // fewer than the 4 missed ticks below
  kneectl::HybridController<S> ctrl(c);
  for (std::uint32_t seq = 0; seq < 10; ++seq) ctrl.tick(counted<S>(S(0.5), seq));
  EXPECT_EQ(ctrl.tick(counted<S>(S(0.5), 14, 4)).fault, FaultCause::none);  // 4 missed, advance 5
  EXPECT_EQ(ctrl.tick(counted<S>(S(0.5), 18)).fault, FaultCause::samples_missing);  // 3 skipped in one period
}

TYPED_TEST(SafetySecondPass, RestoreKeepsALatchedFault) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  ctrl.tick(S(0.5));
  const kneectl::ControllerState<S> before = ctrl.state();
  ctrl.emergency_stop();
  ctrl.restore(before);  // a snapshot from before the fault
  EXPECT_EQ(ctrl.fault(), FaultCause::emergency_stop);
  expect_safe(ctrl.tick(S(0.5)), FaultCause::emergency_stop);
}

struct DampedFall {
  std::uint64_t faulted = 0, flips_at_cap = 0, sign_changes = 0;
};

// The paper run with max_speed 30°/s (the review's setting: it trips at the
// start of the ramp), the knee then held only by the fault damper b.
template <typename S>
DampedFall damped_fall(double damping_per_inertia_rate) {
  kneectl::ClosedLoopConfig<S> cfg{};
  auto& c = cfg.controller;
  c.safety.max_speed_rad_s = deg<S>(30);
  c.safety.fault_damping_Nm_s_rad = static_cast<S>(
      damping_per_inertia_rate * static_cast<double>(c.model.shank.inertia_kgm2) * static_cast<double>(c.rate_hz));
  cfg.duration_ticks = 2000;
  kneectl::ClosedLoop<S> loop(cfg);
  DampedFall r{};
  S previous = S(0);
  loop.run([&](const kneectl::TickRecord<S>& rec) {
    if (rec.command.fault == FaultCause::none) return;
    ++r.faulted;
    const S tau = rec.command.motor_torque_Nm;
    EXPECT_LE(std::abs(tau), c.safety.max_torque_Nm);
    if (tau * previous < S(0)) {
      ++r.sign_changes;
      if (std::abs(tau) == c.safety.max_torque_Nm || std::abs(previous) == c.safety.max_torque_Nm) ++r.flips_at_cap;
    }
    previous = tau;
  });
  return r;
}

TYPED_TEST(SafetySecondPass, TheWorstAcceptedDampingNeverFlipsSignAtTheCap) {
  using S = TypeParam;
  // The largest b validate() accepts brings the knee to rest without a
  // tick-to-tick sign flip at ±cap.
  kneectl::ControllerConfig<S> c{};
  c.safety.fault_damping_Nm_s_rad = static_cast<S>(kneectl::kMaxFaultDampingPerInertiaRate *
                                                   static_cast<double>(c.model.shank.inertia_kgm2) * 100.0 * (1 - 1e-6));
  ASSERT_TRUE(c.validate().ok());
  const DampedFall worst = damped_fall<S>(kneectl::kMaxFaultDampingPerInertiaRate * (1 - 1e-6));
  EXPECT_GT(worst.faulted, 1900u);
  EXPECT_EQ(worst.flips_at_cap, 0u);
  // The knee swings under gravity and its passive spring, so the damper
  // follows the speed's sign through a few swings, not every tick.
  EXPECT_LT(worst.sign_changes, 20u);
  // The measure can fail: past the stability limit 2·J/dt (the review's
  // b = 200 N·m·s/rad is 2.6·J/dt, which validate() now refuses) the safe
  // state itself oscillates at the cap.
  const DampedFall unstable = damped_fall<S>(2.6);
  EXPECT_GT(unstable.flips_at_cap, unstable.faulted / 4);
}

TYPED_TEST(SafetySecondPass, FaultDampingNeverPushesOutPastTheRange) {
  using S = TypeParam;
  auto c = held_at_half_radian<S>(SchedulerType::robot_only);
  c.reference.target_rad = deg<S>(20);
  c.safety.theta_max_rad = deg<S>(30);
  c.safety.theta_margin_rad = deg<S>(2);
  c.safety.fault_damping_Nm_s_rad = S(20);
  ASSERT_TRUE(c.validate().ok());
  kneectl::HybridController<S> ctrl(c);
  // Past θ_max + margin and moving back in (θ falling): the damper would push outward.
  ctrl.tick(deg<S>(34));
  const auto cmd = ctrl.tick(deg<S>(33));
  EXPECT_EQ(cmd.fault, FaultCause::theta_out_of_range);
  EXPECT_LE(cmd.motor_torque_Nm, S(0));
  const auto next = ctrl.tick(deg<S>(32.5));
  EXPECT_LE(next.motor_torque_Nm, S(0));
  // Below θ_min − margin and moving back up: the damper may not pull further down.
  kneectl::HybridController<S> low(c);
  low.tick(deg<S>(-27));
  const auto up = low.tick(deg<S>(-26));
  EXPECT_EQ(up.fault, FaultCause::theta_out_of_range);
  EXPECT_GE(up.motor_torque_Nm, S(0));
}

// issue 19: max_fault_damping_torque_Nm caps the safe state's damping torque
// below max_torque_Nm; 0 (the default) leaves max_torque_Nm alone.
TYPED_TEST(SafetySecondPass, FaultDampingTorqueCapBindsAndIsNeutralWhenOff) {
  using S = TypeParam;
  const auto damping_torque = [](S cap_Nm, S speed_rad_s) {
    kneectl::SafetyConfig<S> c{};
    c.fault_damping_Nm_s_rad = S(20);
    c.max_fault_damping_torque_Nm = cap_Nm;
    EXPECT_TRUE(c.validate().ok());
    const kneectl::SafetySupervisor<S> sup(c, kneectl::StimulatorParams<S>{}, S(0.01));
    kneectl::SafetyState<S> s{};
    s.fault = FaultCause::emergency_stop;
    s.speed_known = true;
    s.speed_rad_s = speed_rad_s;
    s.last_theta_rad = S(0.5);  // inside the range: no range cut
    return sup.safe_output(s);
  };
  // Off: -b·θ̇ up to max_torque_Nm (40 N·m), as before the field existed.
  EXPECT_EQ(damping_torque(S(0), S(1)).motor_torque_Nm, S(-20));
  EXPECT_EQ(damping_torque(S(0), S(3)).motor_torque_Nm, S(-40));
  // On: the smaller cap decides, and the cut is flagged.
  const auto capped = damping_torque(S(5), S(1));
  EXPECT_EQ(capped.motor_torque_Nm, S(-5));
  EXPECT_NE(capped.status & status::torque_limited, 0u);
  EXPECT_EQ(damping_torque(S(5), S(-1)).motor_torque_Nm, S(5));
  EXPECT_EQ(damping_torque(S(50), S(3)).motor_torque_Nm, S(-40));  // above max_torque_Nm: that cap binds
  EXPECT_EQ(damping_torque(S(50), S(1)).motor_torque_Nm, S(-20));  // not reached: unchanged
  // Out of range values are refused, naming the field.
  for (const S bad : {S(-1), S(201), std::numeric_limits<S>::quiet_NaN()}) {
    kneectl::SafetyConfig<S> c{};
    c.max_fault_damping_torque_Nm = bad;
    EXPECT_STREQ(c.validate().field, "max_fault_damping_torque_Nm");
  }
}

// ---- 5. reset and re-init keep the latch -------------------------------------------------

TYPED_TEST(SafetySecondPass, ResetKeepsALatchedFaultPowerOnResetDoesNot) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(held_at_half_radian<S>(SchedulerType::fes_only));
  ctrl.tick(S(0.5));
  ctrl.emergency_stop();
  ctrl.reset();
  EXPECT_EQ(ctrl.fault(), FaultCause::emergency_stop);
  expect_safe(ctrl.tick(S(0.5)), FaultCause::emergency_stop);
  SensorSample<S> valid{};
  valid.theta_rad = S(0.5);
  EXPECT_EQ(ctrl.clear_fault(valid), FaultCause::none);
  EXPECT_EQ(ctrl.tick(S(0.5)).fault, FaultCause::none);
  ctrl.emergency_stop();
  ctrl.power_on_reset();
  EXPECT_EQ(ctrl.fault(), FaultCause::none);
}

// ---- 7. settings that validate but are not safe --------------------------------------------

TYPED_TEST(SafetySecondPass, PlausibilityBoundsRefuseEverySettingThatCanHurt) {
  using S = TypeParam;
  using C = kneectl::ControllerConfig<S>;
  const auto field = [](auto mutate) {
    C c{};
    mutate(c);
    const kneectl::ParamError e = c.validate();
    return std::string(e.ok() ? "" : e.field);
  };
  constexpr S big = std::numeric_limits<S>::max();
  EXPECT_EQ(field([](C&) {}), "");
  // PID output limits must hold 0, min < max.
  EXPECT_EQ(field([](C& c) { c.fes_pid.output_min = S(0.9); }), "output_min");
  EXPECT_EQ(field([](C& c) { c.motor_pid.output_min = S(35); c.motor_pid.output_max = S(35); }), "output_min");
  EXPECT_EQ(field([](C& c) { c.motor_pid.output_min = S(-5); c.motor_pid.output_max = S(-1); }), "output_max");
  EXPECT_EQ(field([](C& c) { c.fes_pid.output_max = S(0); }), "output_min");  // [0, 0]: no room
  // Physical upper bounds.
  EXPECT_EQ(field([=](C& c) { c.safety.max_torque_Nm = big; }), "max_torque_Nm");
  EXPECT_EQ(field([](C& c) { c.safety.max_torque_Nm = S(201); }), "max_torque_Nm");
  EXPECT_EQ(field([](C& c) { c.safety.max_torque_Nm = S(200); }), "");
  EXPECT_EQ(field([=](C& c) { c.safety.max_torque_rate_Nm_s = big; }), "max_torque_rate_Nm_s");
  EXPECT_EQ(field([=](C& c) { c.safety.max_speed_rad_s = big; }), "max_speed_rad_s");
  EXPECT_EQ(field([](C& c) { c.safety.max_speed_rad_s = deg<S>(2001); }), "max_speed_rad_s");
  EXPECT_EQ(field([=](C& c) { c.safety.max_step_rad = big; }), "max_step_rad");
  EXPECT_EQ(field([=](C& c) { c.safety.theta_max_rad = big; }), "theta_max_rad");  // θ_max + margin was inf
  EXPECT_EQ(field([](C& c) { c.safety.theta_max_rad = deg<S>(181); }), "theta_max_rad");
  EXPECT_EQ(field([](C& c) { c.safety.theta_min_rad = deg<S>(-31); }), "theta_min_rad");
  EXPECT_EQ(field([=](C& c) { c.safety.theta_margin_rad = big; }), "theta_margin_rad");
  EXPECT_EQ(field([](C& c) { c.safety.max_repeated_samples = 101; }), "max_repeated_samples");
  EXPECT_EQ(field([](C& c) { c.safety.max_missing_samples = 4'000'000'000u; }), "max_missing_samples");
  // The rate.
  EXPECT_EQ(field([](C& c) { c.rate_hz = S(1); }), "rate_hz");
  EXPECT_EQ(field([](C& c) { c.rate_hz = S(1e-5); }), "rate_hz");
  EXPECT_EQ(field([](C& c) { c.rate_hz = S(19.9); }), "rate_hz");
  EXPECT_EQ(field([](C& c) { c.rate_hz = S(20); }), "");
  // References inside the range of motion.
  EXPECT_EQ(field([](C& c) { c.reference.target_rad = deg<S>(120); }), "reference.target_rad");
  EXPECT_EQ(field([](C& c) { c.safety.theta_min_rad = deg<S>(5); }), "reference.target_rad");  // the ramp starts at 0
  EXPECT_EQ(field([](C& c) {
              c.reference.type = kneectl::ReferenceType::sine;
              c.reference.offset_rad = deg<S>(60);
              c.reference.amplitude_rad = deg<S>(-40);  // peaks at 100°
              c.reference.frequency_hz = S(0.1);
            }),
            "reference.amplitude_rad");
  EXPECT_EQ(field([](C& c) {
              c.reference.type = kneectl::ReferenceType::ramp;
              c.reference.slope_rad_s = S(1);
              c.reference.target_rad = deg<S>(-25);
            }),
            "reference.target_rad");
}

TYPED_TEST(SafetySecondPass, TablePointsOutsideTheRangeAreRefused) {
  using S = TypeParam;
  static kneectl::ReferenceTable<S> table{};
  table.count = 2;
  table.tick[0] = 0;
  table.tick[1] = 100;
  table.angle_rad[0] = S(0);
  table.angle_rad[1] = deg<S>(60);
  kneectl::ControllerConfig<S> c{};
  c.reference.type = kneectl::ReferenceType::table;
  c.reference.table = &table;
  EXPECT_TRUE(c.validate().ok());
  table.angle_rad[1] = deg<S>(95);
  EXPECT_STREQ(c.validate().field, "table_file");
}

}  // namespace
