// Pulse-level stimulation and the fail-operational take-over (issue 22,
// stimulation.hpp, docs/stimulator.md, docs/safety.md), in float and double.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>

#include "kneectl/controller.hpp"

#include "scalar_test_support.hpp"

namespace {

using kneectl::FaultCause, kneectl::Mode, kneectl::SchedulerType;
using kneectl::StimulationConfig, kneectl::StimulationLimiter, kneectl::StimulatorFault, kneectl::StimulatorFaultPolicy;
namespace status = kneectl::status;

template <typename Scalar>
class Stimulation : public ::testing::Test {};
TYPED_TEST_SUITE(Stimulation, kneectl::test::Scalars);

TYPED_TEST(Stimulation, DefaultPulseIsBiphasicAt40HzOnChannel1) {
  using S = TypeParam;
  const StimulationConfig<S> c{};
  const kneectl::BiphasicPulse<S> p = c.pulse(S(42.5));
  EXPECT_EQ(p.channel, 1);
  EXPECT_EQ(p.ramp_pulses, 0);
  EXPECT_EQ(p.current_mA, S(42.5));
  EXPECT_EQ(p.pulse_width_us, S(300));
  EXPECT_EQ(p.interphase_us, S(100));
  EXPECT_NEAR(static_cast<double>(p.period_ms), 25.0, 1e-5);
  EXPECT_TRUE(c.validate(S(100)).ok());
  EXPECT_TRUE(c.validate(S(130)).ok());  // the defaults cut nothing the protocol allows
}

TYPED_TEST(Stimulation, NewtonSquareRootMatchesTheLibrary) {
  using S = TypeParam;
  for (const double x : {1e-12, 0.024, 0.5, 1.0, 2.0, 3.0, 1234.5, 1e30}) {
    const S got = kneectl::detail::sqrt_newton(static_cast<S>(x));
    const S want = std::sqrt(static_cast<S>(x));
    EXPECT_LE(std::abs(got - want), S(2) * std::numeric_limits<S>::epsilon() * want) << x;
  }
  EXPECT_EQ(kneectl::detail::sqrt_newton(S(0)), S(0));
  EXPECT_TRUE(std::isnan(kneectl::detail::sqrt_newton(S(-1))));
  EXPECT_TRUE(std::isnan(kneectl::detail::sqrt_newton(std::numeric_limits<S>::quiet_NaN())));
}

TYPED_TEST(Stimulation, LimitsAreTheFormulas) {
  using S = TypeParam;
  const StimulationConfig<S> c{};
  // I·PW: 100 mA × 300 µs = 30 µC; I·√(2·PW·f)/A = 100·√(0.024)/50.
  EXPECT_NEAR(static_cast<double>(c.charge_uC(S(100))), 30.0, 1e-4);
  EXPECT_NEAR(static_cast<double>(c.rms_density_mA_cm2(S(100))), 100.0 * std::sqrt(0.024) / 50.0, 1e-5);
  StimulationConfig<S> small = c;
  small.electrode_area_cm2 = S(4);  // 2 mA/cm² · 4 cm² / √0.024 = 51.6 mA
  EXPECT_NEAR(static_cast<double>(small.max_current_mA()), 8.0 / std::sqrt(0.024), 1e-3);
  StimulationConfig<S> wide = c;
  wide.pulse_width_us = 1000;  // 40 µC / 1000 µs = 40 mA
  EXPECT_NEAR(static_cast<double>(wide.max_current_mA()), 40.0, 1e-4);
}

TYPED_TEST(Stimulation, ACapThatBreaksALimitIsRefusedNamingIt) {
  using S = TypeParam;
  StimulationConfig<S> c{};
  c.pulse_width_us = 500;  // 100 mA × 500 µs = 50 µC > 40 µC
  EXPECT_STREQ(c.validate(S(100)).field, "max_charge_per_phase_uC");
  EXPECT_TRUE(c.validate(S(80)).ok());  // 40 µC exactly
  c = StimulationConfig<S>{};
  c.electrode_area_cm2 = S(5);  // 100 mA → 3.1 mA/cm²
  EXPECT_STREQ(c.validate(S(100)).field, "max_rms_current_density_mA_cm2");
  EXPECT_TRUE(c.validate(S(60)).ok());  // 1.86 mA/cm²
}

TYPED_TEST(Stimulation, ProtocolRangesAreRefused) {
  using S = TypeParam;
  const auto field_of = [](auto edit) {
    StimulationConfig<S> c{};
    edit(c);
    return std::string(c.validate(S(50)).field == nullptr ? "ok" : c.validate(S(50)).field);
  };
  EXPECT_EQ(field_of([](auto& c) { c.channel = 0; }), "channel");
  EXPECT_EQ(field_of([](auto& c) { c.channel = 9; }), "channel");
  EXPECT_EQ(field_of([](auto& c) { c.channel = 8; }), "ok");
  EXPECT_EQ(field_of([](auto& c) { c.ramp_pulses = 16; }), "ramp_pulses");
  EXPECT_EQ(field_of([](auto& c) { c.pulse_width_us = 5; }), "pulse_width_us");
  EXPECT_EQ(field_of([](auto& c) { c.pulse_width_us = 4096; }), "pulse_width_us");
  EXPECT_EQ(field_of([](auto& c) { c.interphase_us = 9; }), "interphase_us");
  EXPECT_EQ(field_of([](auto& c) { c.frequency_hz = S(2001); }), "frequency_hz");     // period < 0.5 ms
  EXPECT_EQ(field_of([](auto& c) { c.frequency_hz = S(0.05); }), "frequency_hz");     // period > 16383 ms
  EXPECT_EQ(field_of([](auto& c) { c.frequency_hz = S(1500); }), "frequency_hz");     // pulse 700 µs > period 667 µs
  EXPECT_EQ(field_of([](auto& c) { c.frequency_hz = std::numeric_limits<S>::quiet_NaN(); }), "frequency_hz");
  EXPECT_EQ(field_of([](auto& c) { c.electrode_area_cm2 = S(0); }), "electrode_area_cm2");
}

TYPED_TEST(Stimulation, LimiterCutsAboveTheLimitAndSaysSo) {
  using S = TypeParam;
  StimulationConfig<S> c{};
  c.pulse_width_us = 1000;  // limit 40 mA
  const kneectl::StimulatorParams<S> st{};
  const StimulationLimiter<S> lim(c, st, c.max_current_mA(), S(0.01));
  const S u_50 = (S(50) - st.threshold_current_mA) / (st.saturation_current_mA - st.threshold_current_mA);
  const auto out = lim.limit(u_50, st.current_mA(u_50), S(0), 1);
  EXPECT_NEAR(static_cast<double>(out.current_mA), 40.0, 1e-4);
  EXPECT_NEAR(static_cast<double>(st.current_mA(out.u_fes)), 40.0, 1e-4);  // u follows the current (eq 4)
  EXPECT_EQ(out.status, status::pulse_limited);
  const auto inside = lim.limit(S(0.2), st.current_mA(S(0.2)), S(0), 1);
  EXPECT_EQ(inside.status, 0u);
  EXPECT_EQ(inside.u_fes, S(0.2));
  EXPECT_EQ(inside.current_mA, st.current_mA(S(0.2)));
}

TYPED_TEST(Stimulation, SlewLimitsRisesOnlyAndNeverAStop) {
  using S = TypeParam;
  StimulationConfig<S> c{};
  c.max_current_rate_mA_s = S(100);  // 1 mA per tick
  const kneectl::StimulatorParams<S> st{};  // I_t 18.1, I_s 60
  const StimulationLimiter<S> lim(c, st, c.max_current_mA(), S(0.01));
  // From off: the rise starts at the threshold.
  const auto from_off = lim.limit(S(1), S(60), S(0), 1);
  EXPECT_NEAR(static_cast<double>(from_off.current_mA), 19.1, 1e-4);
  EXPECT_EQ(from_off.status, status::current_rate_limited);
  // A rise from 30 mA: 31 mA at most, 33 after three ticks.
  const S u_30 = (S(30) - S(18.1)) / S(41.9);
  EXPECT_NEAR(static_cast<double>(lim.limit(S(1), S(60), u_30, 1).current_mA), 31.0, 1e-3);
  EXPECT_NEAR(static_cast<double>(lim.limit(S(1), S(60), u_30, 3).current_mA), 33.0, 1e-3);
  // A fall and a stop pass at once.
  const auto fall = lim.limit(S(0.01), st.current_mA(S(0.01)), S(1), 1);
  EXPECT_EQ(fall.status, 0u);
  EXPECT_EQ(fall.current_mA, st.current_mA(S(0.01)));
  const auto stop = lim.limit(S(0), S(0), S(1), 1);
  EXPECT_EQ(stop.current_mA, S(0));
  EXPECT_EQ(stop.status, 0u);
}

TYPED_TEST(Stimulation, ControllerCurrentRisesNoFasterThanTheRate) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  c.stimulation.max_current_rate_mA_s = S(50);  // 0.5 mA per 10 ms tick
  ASSERT_TRUE(c.validate().ok());
  kneectl::HybridController<S> ctrl(c);
  S previous_mA = S(0);
  bool limited = false;
  for (int k = 0; k < 300; ++k) {
    const auto cmd = ctrl.tick(S(0));  // the knee hangs: the FES loop asks for more and more
    if (previous_mA > S(0)) {
      EXPECT_LE(cmd.current_mA, previous_mA + S(0.5) + S(1e-3)) << k;
    }
    limited = limited || (cmd.status & status::current_rate_limited) != 0;
    previous_mA = cmd.current_mA;
  }
  EXPECT_TRUE(limited);
  ctrl.emergency_stop();
  EXPECT_EQ(ctrl.tick(S(0)).current_mA, S(0));  // the stop is not rate-limited
}

template <typename S>
kneectl::SensorSample<S> at(S theta_rad) {
  kneectl::SensorSample<S> s{};
  s.theta_rad = theta_rad;
  return s;
}

TYPED_TEST(Stimulation, MotorTakesOverInTheNextTickLatchedAndDegraded) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  c.scheduler.type = SchedulerType::fes_only;  // FES would drive for ever
  kneectl::HybridController<S> ctrl(c);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(ctrl.tick(S(0.3)).mode, Mode::fes);
  ctrl.report_stimulator_fault(StimulatorFault::electrode_error);
  ctrl.report_stimulator_fault(StimulatorFault::link_lost);  // the first cause is kept
  EXPECT_EQ(ctrl.stimulator_fault(), StimulatorFault::electrode_error);
  for (int k = 0; k < 200; ++k) {
    const auto cmd = ctrl.tick(S(0.3));
    EXPECT_EQ(cmd.current_mA, S(0));
    EXPECT_EQ(cmd.u_fes, S(0));
    EXPECT_EQ(cmd.mode, Mode::motor);
    EXPECT_NE(cmd.status & status::degraded, 0u);
    EXPECT_EQ(cmd.status & status::fault, 0u);
    EXPECT_EQ(cmd.fault, FaultCause::none);
  }
  // A sensor fault on top: both outputs 0.
  const auto bad = ctrl.tick(std::numeric_limits<S>::quiet_NaN());
  EXPECT_EQ(bad.fault, FaultCause::measurement_not_finite);
  EXPECT_EQ(bad.motor_torque_Nm, S(0));
  EXPECT_EQ(bad.current_mA, S(0));
  // Clearing the sensor fault does not revive the stimulator.
  EXPECT_EQ(ctrl.clear_fault(at(S(0.3))), FaultCause::none);
  EXPECT_EQ(ctrl.stimulator_fault(), StimulatorFault::electrode_error);
  const auto after = ctrl.tick(S(0.3));
  EXPECT_EQ(after.mode, Mode::motor);
  EXPECT_EQ(after.current_mA, S(0));
  // Clearing the stimulator fault gives FES back.
  ctrl.clear_stimulator_fault();
  EXPECT_EQ(ctrl.tick(S(0.3)).mode, Mode::fes);
}

TYPED_TEST(Stimulation, TakeOverStartsTheMotorFromTheEstimatedFesTorque) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  c.scheduler.type = SchedulerType::fes_only;
  kneectl::HybridController<S> ctrl(c);
  for (int k = 0; k < 300; ++k) static_cast<void>(ctrl.tick(S(0)));  // a hanging knee: FES works hard
  const S alpha = ctrl.state().observer.activation;
  ASSERT_GT(alpha, S(0.05));
  ctrl.report_stimulator_fault(StimulatorFault::electrode_error);
  const auto first = ctrl.tick(S(0));
  // Bumpless: the motor gives what the knee had (0 N·m from the motor, the
  // muscle still active), then more as the estimated muscle torque decays.
  EXPECT_NEAR(static_cast<double>(first.motor_torque_Nm), 0.0, 1e-3);
  S last = first.motor_torque_Nm;
  for (int k = 0; k < 50; ++k) {
    const auto cmd = ctrl.tick(S(0));
    EXPECT_GE(cmd.motor_torque_Nm, last - S(1e-3)) << k;
    last = cmd.motor_torque_Nm;
  }
  EXPECT_GT(last, S(1));
}

TYPED_TEST(Stimulation, AllOffLatchesTheStimulatorFault) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  c.stimulation.on_stimulator_fault = StimulatorFaultPolicy::all_off;
  kneectl::HybridController<S> ctrl(c);
  for (int k = 0; k < 50; ++k) static_cast<void>(ctrl.tick(S(0.3)));
  ctrl.report_stimulator_fault(StimulatorFault::link_lost);
  const auto cmd = ctrl.tick(S(0.3));
  EXPECT_EQ(cmd.fault, FaultCause::stimulator);
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
  EXPECT_EQ(cmd.current_mA, S(0));
  EXPECT_EQ(cmd.status & status::degraded, 0u);
}

TYPED_TEST(Stimulation, ConfigRejectsAnUnknownPolicyAndANonPositiveRate) {
  using S = TypeParam;
  kneectl::ControllerConfig<S> c{};
  c.stimulation.max_current_rate_mA_s = S(0);
  EXPECT_STREQ(c.validate().field, "max_current_rate_mA_s");
  c = kneectl::ControllerConfig<S>{};
  std::uint8_t bad = 7;
  std::memcpy(&c.stimulation.on_stimulator_fault, &bad, 1);
  EXPECT_STREQ(c.validate().field, "on_stimulator_fault");
}

}  // namespace
