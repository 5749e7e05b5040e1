// The open-loop scheduler (issue 21, open_loop.hpp): the table's zero-order
// hold, eq 4 inverted, and HybridController::tick_open_loop with the
// supervisor still binding, in float and double; the patient's own eq 4 in
// ClosedLoop.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "kneectl/closed_loop.hpp"
#include "kneectl/controller.hpp"

#include "scalar_test_support.hpp"

namespace kneectl {
namespace {

using namespace kneectl::test;  // scalar_test_support.hpp
template <typename Scalar>
class OpenLoopCore : public ::testing::Test {};
TYPED_TEST_SUITE(OpenLoopCore, kneectl::test::Scalars);

TYPED_TEST(OpenLoopCore, TableHoldsEachRowUntilTheNext) {
  using S = TypeParam;
  OpenLoopTable<S> t;
  t.count = 3;
  t.tick = {100, 200, 250};
  t.current_mA = {S(20), S(0), S(30)};
  t.motor_torque_Nm = {S(0), S(5), S(-2)};
  ASSERT_TRUE(t.validate().ok());
  EXPECT_EQ(t.current_at(0), S(0));  // before the first row: off
  EXPECT_EQ(t.current_at(99), S(0));
  EXPECT_EQ(t.current_at(100), S(20));
  EXPECT_EQ(t.current_at(199), S(20));
  EXPECT_EQ(t.torque_at(200), S(5));
  EXPECT_EQ(t.current_at(249), S(0));
  EXPECT_EQ(t.current_at(250), S(30));
  EXPECT_EQ(t.torque_at(1'000'000'000), S(-2));  // the last row to the end
  t.tick[2] = 200;  // not increasing
  EXPECT_FALSE(t.validate().ok());
  t.tick[2] = 250;
  t.current_mA[1] = std::numeric_limits<S>::quiet_NaN();
  EXPECT_FALSE(t.validate().ok());
}

TYPED_TEST(OpenLoopCore, CurrentToRecruitmentInvertsEq4) {
  using S = TypeParam;
  const StimulatorParams<S> st{S(18.1), S(60)};
  EXPECT_EQ(u_of_current(st, S(0)), S(0));
  EXPECT_EQ(u_of_current(st, S(18.1)), S(0));  // at the threshold: off (eq 4 at u = 0)
  EXPECT_EQ(u_of_current(st, S(60)), S(1));
  EXPECT_EQ(u_of_current(st, S(90)), S(1));
  EXPECT_EQ(u_of_current(st, std::numeric_limits<S>::quiet_NaN()), S(0));
  for (const double u : {0.01, 0.25, 0.5, 0.999})
    EXPECT_NEAR(static_cast<double>(u_of_current(st, st.current_mA(static_cast<S>(u)))), u,
                sizeof(S) == 4 ? 2e-5 : 1e-14);
}

TYPED_TEST(OpenLoopCore, TickOpenLoopPassesTheSupervisor) {
  using S = TypeParam;
  ControllerConfig<S> c;
  c.scheduler.type = SchedulerType::open_loop;
  c.safety.max_current_mA = S(40);
  c.safety.max_torque_Nm = S(10);
  ASSERT_TRUE(c.validate().ok());
  HybridController<S> ctrl(c);
  SensorSample<S> s{};
  s.theta_rad = deg<S>(30);
  // Within the caps: the table's values, current through eq 4 and back.
  Command<S> cmd = ctrl.tick_open_loop(s, {S(3), S(25)});
  EXPECT_EQ(cmd.motor_torque_Nm, S(3));
  EXPECT_NEAR(static_cast<double>(cmd.current_mA), 25.0, sizeof(S) == 4 ? 1e-4 : 1e-12);
  EXPECT_EQ(cmd.mode, Mode::fes);
  // Beyond the caps: cut, and the bits say so.
  cmd = ctrl.tick_open_loop(s, {S(30), S(55)});
  EXPECT_EQ(cmd.motor_torque_Nm, S(10));
  EXPECT_LE(cmd.current_mA, S(40));
  EXPECT_NE(cmd.status & status::torque_limited, 0u);
  EXPECT_NE(cmd.status & status::current_limited, 0u);
  // Torque only: reported as the motor's.
  cmd = ctrl.tick_open_loop(s, {S(2), S(0)});
  EXPECT_EQ(cmd.mode, Mode::motor);
  EXPECT_EQ(cmd.current_mA, S(0));
  // At the range limit nothing pushes further out.
  HybridController<S> edge(c);
  SensorSample<S> at_max{};
  at_max.theta_rad = c.safety.theta_max_rad;
  cmd = edge.tick_open_loop(at_max, {S(5), S(30)});
  EXPECT_EQ(cmd.fault, FaultCause::none);
  EXPECT_EQ(cmd.u_fes, S(0));
  EXPECT_LE(cmd.motor_torque_Nm, S(0));
  EXPECT_NE(cmd.status & status::range_limited, 0u);
  // A bad sample latches the fault: 0 mA, 0 N·m whatever the table says.
  s.theta_rad = std::numeric_limits<S>::quiet_NaN();
  cmd = ctrl.tick_open_loop(s, {S(5), S(30)});
  EXPECT_EQ(cmd.fault, FaultCause::measurement_not_finite);
  s.theta_rad = deg<S>(30);
  cmd = ctrl.tick_open_loop(s, {S(5), S(30)});
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
  EXPECT_EQ(cmd.current_mA, S(0));
  // Under open_loop a plain tick() has no table: no output, no loop.
  HybridController<S> plain(c);
  s.theta_rad = deg<S>(0);
  cmd = plain.tick(s);
  EXPECT_EQ(cmd.motor_torque_Nm, S(0));
  EXPECT_EQ(cmd.current_mA, S(0));
}

TYPED_TEST(OpenLoopCore, ThePatientSeesTheCurrent) {
  using S = TypeParam;
  OpenLoopTable<S> t;
  t.count = 1;
  t.tick = {0};
  t.current_mA = {S(19)};  // u = 0.0215 of the controller's eq 4: the knee rises ~15 deg
  ClosedLoopConfig<S> cfg;
  cfg.controller.scheduler.type = SchedulerType::open_loop;
  cfg.open_loop_table = &t;
  cfg.duration_ticks = 300;
  // The patient's threshold is above 19 mA: no recruitment at all.
  cfg.patient_stimulator.threshold_current_mA = S(20);
  ClosedLoop<S> off(cfg);
  S activation_off = S(-1);
  off.run([&](const TickRecord<S>& r) { activation_off = r.state[state_index::activation]; });
  EXPECT_EQ(activation_off, S(0));
  // The same as the controller's: u = (19 − 18.1) / (60 − 18.1), reached as α.
  cfg.patient_stimulator = cfg.controller.stimulator;
  ClosedLoop<S> on(cfg);
  S activation_on = S(0);
  on.run([&](const TickRecord<S>& r) { activation_on = r.state[state_index::activation]; });
  EXPECT_NEAR(static_cast<double>(activation_on), (19.0 - 18.1) / (60.0 - 18.1), 1e-5);
}

}  // namespace
}  // namespace kneectl
