// The safety supervisor through HybridController, in float and double: each
// protection of docs/safety.md's hazard table has a test here that fails
// without it (the rows name these tests).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <algorithm>
#include <numbers>
#include <string>

#include "kneectl/controller.hpp"

#include "scalar_test_support.hpp"

namespace {

using namespace kneectl::test;  // scalar_test_support.hpp
using kneectl::FaultCause, kneectl::Mode, kneectl::SchedulerType, kneectl::SensorSample;
namespace status = kneectl::status;

template <typename Scalar>
class Safety : public ::testing::Test {};
TYPED_TEST_SUITE(Safety, kneectl::test::Scalars);

// ---- output limits -------------------------------------------------------------

TYPED_TEST(Safety, CurrentCapHoldsWhateverThePidAsks) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.safety.max_current_mA = S(40);  // below the stimulator's 60 mA saturation
  kneectl::HybridController<S> ctrl(c);
  bool limited = false;
  for (int k = 0; k < 300; ++k) {  // knee held at 0 while the target rises: u runs to 1
    const auto cmd = ctrl.tick(S(0));
    ASSERT_LE(cmd.current_mA, S(40));
    const S u_at_cap = (S(40) - c.stimulator.threshold_current_mA) /
                       (c.stimulator.saturation_current_mA - c.stimulator.threshold_current_mA);
    ASSERT_LE(cmd.u_fes, u_at_cap);
    limited = limited || (cmd.status & status::current_limited) != 0;
  }
  EXPECT_TRUE(limited);
}

TYPED_TEST(Safety, TorqueCapHoldsWhateverThePidAsks) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::robot_only));
  bool limited = false;
  for (int k = 0; k < 300; ++k) {  // stuck at 0: the integrator winds and asks for ever more
    const auto cmd = ctrl.tick(S(0));
    ASSERT_LE(std::abs(cmd.motor_torque_Nm), S(40));
    limited = limited || (cmd.status & status::torque_limited) != 0;
  }
  EXPECT_TRUE(limited);
}

TYPED_TEST(Safety, TorqueSlewLimitBoundsEveryStepIncludingTheHandOver) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::pdt);
  c.scheduler.dwell_ticks = 0;
  c.scheduler.period_ticks = 50;
  c.scheduler.fatigue_threshold = S(0.5);
  c.safety.max_torque_rate_Nm_s = S(100);  // 1 N·m per 10 ms tick
  kneectl::HybridController<S> ctrl(c);
  S previous = S(0);
  bool limited = false, faded = false;
  for (int k = 0; k < 200; ++k) {
    // Tired for the first stage's ticks (motor), rested afterwards (FES again at tick 50).
    const auto cmd = ctrl.tick(S(0.2), k < 50 ? S(0.1) : S(1));
    ASSERT_LE(std::abs(cmd.motor_torque_Nm - previous), S(1) + S(1e-4)) << "tick " << k;
    limited = limited || (cmd.status & status::torque_rate_limited) != 0;
    // After the hand-over to FES the motor torque fades instead of dropping.
    if (k == 50) faded = cmd.mode == Mode::fes && cmd.motor_torque_Nm != S(0);
    previous = cmd.motor_torque_Nm;
  }
  EXPECT_TRUE(limited);
  EXPECT_TRUE(faded);
}

TYPED_TEST(Safety, SoftRangeCutsCommandsThatDriveFurtherOut) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::robot_only);
  c.reference.target_rad = deg<S>(120);  // a target past the range
  c.reference.ramp_s = S(0);
  c.safety.max_torque_Nm = S(1000);
  {
    kneectl::HybridController<S> ctrl(c);
    const auto cmd = ctrl.tick(deg<S>(91));  // past theta_max (90°), inside the 5° margin
    EXPECT_EQ(cmd.fault, FaultCause::none);
    EXPECT_EQ(cmd.motor_torque_Nm, S(0));
    EXPECT_TRUE(cmd.status & status::range_limited);
  }
  {
    auto f = c;
    f.scheduler.type = SchedulerType::fes_only;
    kneectl::HybridController<S> ctrl(f);
    const auto cmd = ctrl.tick(deg<S>(90));
    EXPECT_EQ(cmd.u_fes, S(0));
    EXPECT_EQ(cmd.current_mA, S(0));
    EXPECT_TRUE(cmd.status & status::range_limited);
  }
  {
    c.reference.target_rad = deg<S>(-60);
    kneectl::HybridController<S> ctrl(c);
    const auto cmd = ctrl.tick(deg<S>(-21));  // past theta_min (−20°)
    EXPECT_EQ(cmd.motor_torque_Nm, S(0));
    EXPECT_TRUE(cmd.status & status::range_limited);
    // A command back into the range is allowed.
    c.reference.target_rad = deg<S>(0);
    kneectl::HybridController<S> back(c);
    EXPECT_GT(back.tick(deg<S>(-21)).motor_torque_Nm, S(0));
  }
}

TYPED_TEST(Safety, RangeCutWinsOverTheSlewLimit) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::robot_only);
  c.reference.target_rad = deg<S>(120);
  c.reference.ramp_s = S(0);
  c.safety.max_torque_rate_Nm_s = S(100);
  c.safety.max_speed_rad_s = S(10);  // the scripted 5.5° step below is not the point here
  kneectl::HybridController<S> ctrl(c);
  for (int k = 0; k < 60; ++k) ctrl.tick(deg<S>(85));  // the torque slews up to the 40 N·m cap
  ASSERT_GT(ctrl.tick(deg<S>(85)).motor_torque_Nm, S(30));
  const auto cmd = ctrl.tick(deg<S>(90.5));  // at the limit: the outward push stops in this tick
  EXPECT_EQ(cmd.fault, FaultCause::none);
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
  EXPECT_TRUE(cmd.status & status::range_limited);
}

// ---- measurement faults ------------------------------------------------------------

// Runs `before` good ticks at θ = 0.1 rad, then `bad`, and checks the same
// tick is safe and the cause latched.
template <typename S>
void expect_fault_in_same_tick(kneectl::HybridController<S>& ctrl, const SensorSample<S>& bad, FaultCause cause) {
  for (std::uint32_t k = 0; k < 20; ++k) ASSERT_EQ(ctrl.tick(sample<S>(S(0.1), k, true)).fault, FaultCause::none);
  const auto cmd = ctrl.tick(bad);
  EXPECT_EQ(cmd.fault, cause);
  EXPECT_TRUE(cmd.status & status::fault);
  EXPECT_EQ(cmd.current_mA, S(0));
  EXPECT_EQ(cmd.u_fes, S(0));
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
}

TYPED_TEST(Safety, NonFiniteMeasurementFaults) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  expect_fault_in_same_tick(ctrl, sample<S>(std::numeric_limits<S>::quiet_NaN(), 20, true),
                            FaultCause::measurement_not_finite);
}

TYPED_TEST(Safety, JumpBetweenSamplesFaults) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  expect_fault_in_same_tick(ctrl, sample<S>(S(0.1) + deg<S>(11), 20, true), FaultCause::measurement_jump);
}

TYPED_TEST(Safety, SpeedFromSuccessiveSamplesFaults) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  // 3° in one tick is 300°/s: above the 200°/s limit, below the 10° jump.
  expect_fault_in_same_tick(ctrl, sample<S>(S(0.1) + deg<S>(3), 20, true), FaultCause::speed_limit);
}

TYPED_TEST(Safety, HardRangeFaults) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.safety.max_step_rad = S(10);
  c.safety.max_speed_rad_s = S(1000);
  kneectl::HybridController<S> ctrl(c);
  expect_fault_in_same_tick(ctrl, sample<S>(deg<S>(95.5), 20, true), FaultCause::theta_out_of_range);
}

TYPED_TEST(Safety, RepeatedSampleCounterFaultsAfterTheAllowedRepeats) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  for (std::uint32_t k = 0; k < 20; ++k) ctrl.tick(sample<S>(S(0.1), k, true));
  for (int r = 1; r <= 5; ++r) {  // max_repeated_samples = 5 repeats are tolerated
    const auto cmd = ctrl.tick(sample<S>(S(0.1), 19, true));
    ASSERT_EQ(cmd.fault, FaultCause::none) << "repeat " << r;
    ASSERT_TRUE(cmd.status & status::sample_repeated);
  }
  const auto cmd = ctrl.tick(sample<S>(S(0.1), 19, true));
  EXPECT_EQ(cmd.fault, FaultCause::sample_repeated);
  EXPECT_EQ(cmd.current_mA, S(0));
}

TYPED_TEST(Safety, MissingSamplesFaultAndTheCounterMayWrap) {
  using S = TypeParam;
  {
    kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
    EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 0xFFFFFFFEu, true)).fault, FaultCause::none);
    EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 0xFFFFFFFFu, true)).fault, FaultCause::none);
    EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 0u, true)).fault, FaultCause::none);       // wraps
    EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 6u, true)).fault, FaultCause::none);       // 5 missing: allowed
    EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 13u, true)).fault, FaultCause::samples_missing);  // 6 missing
  }
}

TYPED_TEST(Safety, MissedTicksAdvanceTimeIntegratorsAndFatigue) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.reference.ramp_s = S(0);  // constant target
  kneectl::HybridController<S> late(c), on_time(c);
  late.tick(S(0.5));
  on_time.tick(S(0.5));
  for (int k = 0; k < 3; ++k) on_time.tick(S(0.5));
  SensorSample<S> s = sample<S>(S(0.5));
  s.missed_ticks = 3;
  const auto cmd_late = late.tick(s);
  const auto cmd_on_time = on_time.tick(S(0.5));
  EXPECT_EQ(cmd_late.tick, cmd_on_time.tick);
  EXPECT_TRUE(cmd_late.status & status::ticks_missed);
  // The integrator saw the whole elapsed time (one rectangle of 4 dt, the
  // on-time controller four rectangles of dt of the same error).
  EXPECT_NEAR(late.state().fes_pid.integral_rad_s, on_time.state().fes_pid.integral_rad_s, S(1e-6));
  EXPECT_LT(late.fatigue_estimate(), S(1));  // the held stimulation tired the muscle model
  s.missed_ticks = 6;  // one more than max_missed_ticks
  EXPECT_EQ(late.tick(s).fault, FaultCause::ticks_missed);
}

TYPED_TEST(Safety, EmergencyStopInputAndCallBothLatch) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  SensorSample<S> stop = sample<S>(S(0.1), 20, true);
  stop.emergency_stop = true;
  expect_fault_in_same_tick(ctrl, stop, FaultCause::emergency_stop);
  EXPECT_EQ(ctrl.clear_fault(stop), FaultCause::emergency_stop);  // refused while asserted

  kneectl::HybridController<S> other(config_for<S>(SchedulerType::robot_only));
  other.tick(S(0.1));
  other.emergency_stop();
  const auto cmd = other.tick(S(0.1));
  EXPECT_EQ(cmd.fault, FaultCause::emergency_stop);
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
}

TYPED_TEST(Safety, NonFiniteOutputFaults) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::robot_only);
  c.reference.ramp_s = S(0);  // e = 60° = 1.05 rad from the first tick
  c.motor_pid.gains.kp = std::numeric_limits<S>::max();
  kneectl::HybridController<S> ctrl(c);
  const auto cmd = ctrl.tick(S(0));  // kp·e overflows to +inf: caught in the same tick
  EXPECT_EQ(cmd.fault, FaultCause::output_not_finite);
  EXPECT_TRUE(cmd.status & status::output_not_finite);
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
  EXPECT_EQ(ctrl.tick(S(0)).fault, FaultCause::output_not_finite);
}

// ---- the latch and the clear ----------------------------------------------------------

TYPED_TEST(Safety, FaultLatchesWithItsFirstCauseUntilCleared) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  expect_fault_in_same_tick(ctrl, sample<S>(std::numeric_limits<S>::quiet_NaN(), 20, true),
                            FaultCause::measurement_not_finite);
  for (std::uint32_t k = 21; k < 200; ++k) {  // good samples again, and an e-stop: still the first cause
    SensorSample<S> s = sample<S>(S(0.1), k, true);
    s.emergency_stop = k == 50;
    const auto cmd = ctrl.tick(s);
    ASSERT_EQ(cmd.fault, FaultCause::measurement_not_finite);
    ASSERT_EQ(cmd.current_mA, S(0));
  }
  EXPECT_EQ(ctrl.clear_fault(sample<S>(std::numeric_limits<S>::quiet_NaN())), FaultCause::measurement_not_finite);
  EXPECT_EQ(ctrl.clear_fault(sample<S>(deg<S>(120))), FaultCause::theta_out_of_range);
  EXPECT_EQ(ctrl.fault(), FaultCause::measurement_not_finite);
  EXPECT_EQ(ctrl.clear_fault(sample<S>(S(0.1), 200, true)), FaultCause::none);
  EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 201, true)).fault, FaultCause::none);
}

TYPED_TEST(Safety, ClearKeepsTheFatigueEstimateAndRestartsBumplessly) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::robot_only);
  c.reference.ramp_s = S(0);
  kneectl::HybridController<S> ctrl(c);
  for (int k = 0; k < 10; ++k) ctrl.tick(S(0.5));
  ctrl.emergency_stop();
  ctrl.tick(S(0.5));
  ASSERT_TRUE(ctrl.seed_fatigue_estimate(S(0.9)));
  const S mu_before = ctrl.fatigue_estimate();
  SensorSample<S> s = sample<S>(S(0.5));
  ASSERT_EQ(ctrl.clear_fault(s), FaultCause::none);
  EXPECT_EQ(ctrl.fatigue_estimate(), mu_before);
  // The error is 0.55 rad: restarted plainly, kp·e alone would be 127 N·m
  // (capped at 40). Bumpless, the first tick continues from the 0 N·m
  // applied, and the torque then grows with the integral.
  const auto first = ctrl.tick(s);
  EXPECT_EQ(first.fault, FaultCause::none);
  EXPECT_LT(std::abs(first.motor_torque_Nm), S(1e-3));
  const auto second = ctrl.tick(s);
  EXPECT_GT(second.motor_torque_Nm, S(0));  // toward the target
  EXPECT_LT(second.motor_torque_Nm, S(3));
}

TYPED_TEST(Safety, FaultDampingIsBoundedAndOnlyWithABelievableSpeed) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.safety.fault_damping_Nm_s_rad = S(100);
  c.safety.max_torque_Nm = S(5);
  {
    kneectl::HybridController<S> ctrl(c);
    ctrl.tick(S(0.1));
    ctrl.tick(S(0.1) + deg<S>(1));  // 100°/s = 1.75 rad/s
    SensorSample<S> stop = sample<S>(S(0.1) + deg<S>(2));
    stop.emergency_stop = true;
    const auto cmd = ctrl.tick(stop);
    EXPECT_EQ(cmd.fault, FaultCause::emergency_stop);
    EXPECT_EQ(cmd.motor_torque_Nm, S(-5));  // −100 · 1.75 capped at −5
    EXPECT_EQ(cmd.current_mA, S(0));
  }
  {
    kneectl::HybridController<S> ctrl(c);
    ctrl.tick(S(0.1));
    ctrl.tick(S(0.1) + deg<S>(1));
    const auto cmd = ctrl.tick(std::numeric_limits<S>::quiet_NaN());
    EXPECT_EQ(cmd.motor_torque_Nm, S(0));  // no speed to damp after a sensor fault
  }
}

TYPED_TEST(Safety, SeedFatigueEstimateRejectsOutOfRange) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::pdt));
  EXPECT_FALSE(ctrl.seed_fatigue_estimate(S(1.5)));
  EXPECT_FALSE(ctrl.seed_fatigue_estimate(std::numeric_limits<S>::quiet_NaN()));
  EXPECT_FALSE(ctrl.seed_fatigue_estimate(S(0.9), S(2)));
  EXPECT_EQ(ctrl.fatigue_estimate(), S(1));
  EXPECT_TRUE(ctrl.seed_fatigue_estimate(S(0.9)));
  EXPECT_NEAR(ctrl.fatigue_estimate(), S(0.9), S(1e-6));
  // The scheduler reads it: past the dwell the motor takes over at once.
  for (int k = 0; k < 1000; ++k) ctrl.tick(S(0));
  EXPECT_EQ(ctrl.tick(S(0)).mode, Mode::motor);
}

TYPED_TEST(Safety, ClearWithoutACounterThenCountedSamplesIsNotAGap) {
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::fes_only));
  ctrl.emergency_stop();
  ctrl.tick(sample<S>(S(0.1), 500, true));
  ASSERT_EQ(ctrl.clear_fault(sample<S>(S(0.1))), FaultCause::none);  // no counter given
  EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 900, true)).fault, FaultCause::none);
  EXPECT_EQ(ctrl.tick(sample<S>(S(0.1), 901, true)).fault, FaultCause::none);
}

TYPED_TEST(Safety, FaultDampingStopsWhenTheSamplesStopComing) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.safety.fault_damping_Nm_s_rad = S(2);
  kneectl::HybridController<S> ctrl(c);
  ctrl.tick(sample<S>(S(0.1), 1, true));
  ctrl.tick(sample<S>(S(0.1) + deg<S>(1), 2, true));
  SensorSample<S> stop = sample<S>(S(0.1) + deg<S>(2), 3, true);
  stop.emergency_stop = true;
  EXPECT_LT(ctrl.tick(stop).motor_torque_Nm, S(0));  // damping against 100°/s
  EXPECT_EQ(ctrl.tick(stop).motor_torque_Nm, S(0));   // the same counter again: no believable speed
}

TYPED_TEST(Safety, NonFiniteFatigueEstimateFaults) {
  using S = TypeParam;
  auto c = config_for<S>(SchedulerType::fes_only);
  c.observer.activation_tau_s = S(1e-4);  // 1 substep of 10 ms: the observer's RK4 is unstable
  c.observer_substeps = 1;
  // validate() refuses this configuration; the tick's own guard is the
  // second line, for a caller that skipped validate().
  EXPECT_STREQ(c.validate().field, "substeps");
  kneectl::HybridController<S> ctrl(c);
  FaultCause cause = FaultCause::none;
  for (int k = 0; k < 200 && cause == FaultCause::none; ++k) {
    const auto cmd = ctrl.tick(S(0));
    cause = cmd.fault;
    if (cause != FaultCause::none) {
      EXPECT_EQ(cmd.current_mA, S(0));
    }
  }
  EXPECT_EQ(cause, FaultCause::estimate_not_finite);
}

// ---- configuration ---------------------------------------------------------------------

TYPED_TEST(Safety, ValidateRejectsUnsafeOrInconsistentLimits) {
  using S = TypeParam;
  const auto field = [](auto mutate) {
    kneectl::ControllerConfig<S> c{};
    mutate(c);
    const kneectl::ParamError e = c.validate();
    return std::string(e.ok() ? "" : e.field);
  };
  using C = kneectl::ControllerConfig<S>;
  EXPECT_EQ(field([](C&) {}), "");
  EXPECT_EQ(field([](C& c) { c.safety.max_current_mA = S(131); }), "max_current_mA");
  EXPECT_EQ(field([](C& c) { c.safety.max_current_mA = S(10); }), "max_current_mA");  // below I_t = 18.1
  EXPECT_EQ(field([](C& c) { c.stimulator.saturation_current_mA = S(500); }), "saturation_current_mA");
  EXPECT_EQ(field([](C& c) { c.safety.max_torque_Nm = S(0); }), "max_torque_Nm");
  EXPECT_EQ(field([](C& c) { c.safety.max_torque_rate_Nm_s = S(-1); }), "max_torque_rate_Nm_s");
  EXPECT_EQ(field([](C& c) { c.safety.max_torque_rate_Nm_s = std::numeric_limits<S>::quiet_NaN(); }),
            "max_torque_rate_Nm_s");
  EXPECT_EQ(field([](C& c) { c.safety.theta_max_rad = c.safety.theta_min_rad; }), "theta_max_rad");
  EXPECT_EQ(field([](C& c) { c.safety.theta_margin_rad = S(-0.1); }), "theta_margin_rad");
  EXPECT_EQ(field([](C& c) { c.safety.max_speed_rad_s = std::numeric_limits<S>::infinity(); }), "max_speed_rad_s");
  EXPECT_EQ(field([](C& c) { c.safety.max_step_rad = S(0); }), "max_step_rad");
  EXPECT_EQ(field([](C& c) { c.safety.max_missed_ticks = 101; }), "max_missed_ticks");
  EXPECT_EQ(field([](C& c) { c.safety.fault_damping_Nm_s_rad = S(-1); }), "fault_damping_Nm_s_rad");
  // Bounds that keep a tick finite (fuzz findings F-capi-1 to F-capi-3).
  EXPECT_EQ(field([](C& c) { c.rate_hz = S(20000); }), "rate_hz");
  EXPECT_EQ(field([](C& c) { c.observer_substeps = 2'000'000; }), "substeps");
  EXPECT_EQ(field([](C& c) { c.observer.activation_tau_s = S(1e-4); }), "substeps");  // 10 substeps: h/τ = 10
  EXPECT_EQ(field([](C& c) {
              c.reference.type = kneectl::ReferenceType::sine;
              c.reference.frequency_hz = S(60);  // above 100 Hz / 2
            }),
            "reference.frequency_hz");
}

TYPED_TEST(Safety, DefaultsDoNotBindInThePaperScenario) {
  // The controller alone on the paper's measured angles would need the plant;
  // here: a default controller tracking a slow ramp never sets a limit bit.
  using S = TypeParam;
  kneectl::HybridController<S> ctrl(config_for<S>(SchedulerType::pdt));
  constexpr std::uint32_t limit_bits = status::fault | status::current_limited | status::torque_limited |
                                       status::torque_rate_limited | status::range_limited;
  for (int k = 0; k < 1000; ++k) {
    const S theta = deg<S>(60.0 * std::min(1.0, k / 500.0));  // the paper's 5 s ramp to 60°
    ASSERT_EQ(ctrl.tick(theta).status & limit_bits, 0u) << "tick " << k;
  }
}

}  // namespace
