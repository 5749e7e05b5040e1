// A seeded property test of the safety supervisor (issue 10): 1,000 random
// fault scenarios on the paper knee, through ClosedLoop and the FaultInjector
// knee_sim uses. Fault type, time and size vary, and so do the gains, unstable
// ones included. On every tick: current ≤ cap, |τ| ≤ cap, |Δτ| ≤ rate·dt when
// the slew limit is on (the range cut and the safe state may step toward 0),
// a fault gives 0 mA in that tick, no output is NaN, and nothing leaves the
// fault state without a clear.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "sim/fault_injection.hpp"
#include "sim/seeded_rng.hpp"
#include "kneectl/closed_loop.hpp"

namespace {

struct Rng {  // src/sim/seeded_rng.hpp's splitmix64: the same stream everywhere
  std::uint64_t s;
  std::uint64_t next() { return kneectl::rng::splitmix64(s); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * kneectl::rng::uniform01(s); }
  std::uint64_t below(std::uint64_t n) { return kneectl::rng::splitmix64(s) % n; }
};

constexpr double kDegToRad = 3.141592653589793 / 180.0;
constexpr std::uint64_t kTicks = 1500;  // 15 s per scenario

TEST(SafetyProperty, ThousandRandomFaultScenariosKeepEveryInvariantOnEveryTick) {
  Rng rng{20261215};
  std::uint64_t faulted_runs = 0, cleared_runs = 0;
  for (int scenario = 0; scenario < 1000; ++scenario) {
    kneectl::ClosedLoopConfig<double> cfg{};
    cfg.duration_ticks = kTicks;
    auto& c = cfg.controller;
    const std::uint64_t type = rng.below(3);
    c.scheduler.type = type == 0 ? kneectl::SchedulerType::pdt
                                 : type == 1 ? kneectl::SchedulerType::fes_only : kneectl::SchedulerType::robot_only;
    c.scheduler.dwell_ticks = 300;
    c.scheduler.period_ticks = 400;
    // Gains from a tenth to 20 times the paper's: the top end is unstable.
    c.motor_pid.gains = {231.17 * rng.uniform(0.1, 20), 454.32 * rng.uniform(0.0, 20), 45.39 * rng.uniform(0.0, 20)};
    c.fes_pid.gains.kp *= rng.uniform(0.1, 20);
    c.fes_pid.gains.ki *= rng.uniform(0.0, 20);
    c.fes_pid.gains.kd *= rng.uniform(0.0, 20);
    c.safety.max_current_mA = rng.uniform(20, 130);
    c.safety.max_torque_Nm = rng.uniform(5, 60);
    if (rng.below(2) == 0) c.safety.max_torque_rate_Nm_s = rng.uniform(20, 2000);
    if (rng.below(2) == 0) c.motor_pid.anti_windup = kneectl::AntiWindup::back_calculation;
    if (rng.below(2) == 0) c.fes_pid.anti_windup = kneectl::AntiWindup::conditional_integration;
    ASSERT_TRUE(c.validate().ok()) << "scenario " << scenario;

    kneectl::FaultConfig f{};
    f.seed = rng.next();
    const std::uint64_t at = rng.below(kTicks);
    switch (rng.below(8)) {
      case 0: f.noise_rad = rng.uniform(0, 2) * kDegToRad; break;
      case 1: f.stuck_from_tick = at; break;
      case 2: f.frozen_from_tick = at; break;
      case 3: f.dropout_from_tick = at; f.dropout_ticks = rng.below(50) + 1; break;
      case 4: f.spike_tick = at; f.spike_rad = rng.uniform(-60, 60) * kDegToRad; break;
      case 5: f.missed_from_tick = at; f.missed_ticks = rng.below(12); break;
      case 6: f.disturbance_Nm = rng.uniform(-80, 80); f.disturbance_from_tick = at; break;
      default: f.fes_delay_ticks = rng.below(10); f.quantisation_rad = rng.uniform(0, 1) * kDegToRad; break;
    }
    const bool clears = rng.below(2) == 0;
    if (clears) f.clear_fault_tick = at + rng.below(300) + 1;
    kneectl::FaultInjector faults(f);

    kneectl::ClosedLoop<double> loop(cfg);
    kneectl::Rk4Stepper<double> stepper{10};
    const double dt_s = 1.0 / c.rate_hz;
    double previous_torque_Nm = 0.0;
    kneectl::FaultCause latched = kneectl::FaultCause::none;
    bool any_fault = false;
    std::uint64_t failures = 0;
    const auto check = [&](const kneectl::TickRecord<double>& r) {
      const kneectl::Command<double>& cmd = r.command;
      const bool ok_finite = std::isfinite(cmd.motor_torque_Nm) && std::isfinite(cmd.u_fes) && std::isfinite(cmd.current_mA);
      const bool ok_caps = cmd.current_mA <= c.safety.max_current_mA && std::abs(cmd.motor_torque_Nm) <= c.safety.max_torque_Nm &&
                           cmd.u_fes >= 0.0 && cmd.u_fes <= 1.0;
      const bool faulted = cmd.fault != kneectl::FaultCause::none;
      const bool ok_safe = !faulted || (cmd.current_mA == 0.0 && cmd.u_fes == 0.0 && cmd.motor_torque_Nm == 0.0);
      // The slew limit, except where the range cut or the safe state step toward 0.
      const bool exempt = faulted || (cmd.status & kneectl::status::range_limited) != 0;
      const double max_step = c.safety.max_torque_rate_Nm_s * dt_s * (1.0 + 1e-9) + 1e-12;
      const bool missed = (cmd.status & kneectl::status::ticks_missed) != 0;
      const bool ok_slew = exempt || missed || std::abs(cmd.motor_torque_Nm - previous_torque_Nm) <= max_step;
      // A latched fault only ends at the scheduled clear.
      const bool ok_latch = latched == kneectl::FaultCause::none || cmd.fault == latched ||
                            (f.clear_fault_tick && r.tick >= *f.clear_fault_tick);
      if (!(ok_finite && ok_caps && ok_safe && ok_slew && ok_latch) && failures++ < 3) {
        ADD_FAILURE() << "scenario " << scenario << " tick " << r.tick << ": finite " << ok_finite << " caps " << ok_caps
                      << " safe " << ok_safe << " slew " << ok_slew << " latch " << ok_latch << " torque "
                      << cmd.motor_torque_Nm << " current " << cmd.current_mA << " fault "
                      << static_cast<int>(cmd.fault);
      }
      if (faulted) any_fault = true;
      if (latched == kneectl::FaultCause::none || cmd.fault == kneectl::FaultCause::none) latched = cmd.fault;
      previous_torque_Nm = cmd.motor_torque_Nm;
    };
    const kneectl::RunResult result = loop.run(stepper, check, faults);
    // The plant itself may run away under a disturbance the actuators cannot
    // hold (the knee has no end stop strong enough); the commands stay checked up to there.
    EXPECT_TRUE(result.status == kneectl::RunStatus::completed || result.status == kneectl::RunStatus::non_finite_state)
        << "scenario " << scenario;
    faulted_runs += any_fault ? 1 : 0;
    cleared_runs += clears ? 1 : 0;
  }
  // The scenarios do exercise the latch (a property that never faults proves little).
  EXPECT_GT(faulted_runs, 300u);
  RecordProperty("faulted_runs", static_cast<int>(faulted_runs));
  std::printf("[ safety property ] 1000 scenarios, %llu with a fault, %llu with a scheduled clear\n",
              static_cast<unsigned long long>(faulted_runs), static_cast<unsigned long long>(cleared_runs));
}

// Issue 20: the injector's sensor counts periods, not reads, so honest missed
// ticks (within max_missed_ticks) agree with the counter's advance and do not
// trip the new missed-ticks cross-check, while more than the limit still does.
TEST(SafetyProperty, InjectedMissedTicksAgreeWithTheSensorCounter) {
  for (const std::uint64_t missed : {1u, 3u, 5u, 6u}) {
    kneectl::ClosedLoopConfig<double> cfg{};
    cfg.duration_ticks = 1000;
    kneectl::FaultConfig f{};
    f.missed_from_tick = 500;
    f.missed_ticks = missed;
    kneectl::FaultInjector faults(f);
    kneectl::ClosedLoop<double> loop(cfg);
    kneectl::Rk4Stepper<double> stepper{10};
    kneectl::FaultCause first = kneectl::FaultCause::none;
    bool saw_missed = false;
    const kneectl::RunResult result = loop.run(stepper, [&](const kneectl::TickRecord<double>& r) {
      if (first == kneectl::FaultCause::none) first = r.command.fault;
      if ((r.command.status & kneectl::status::ticks_missed) != 0) saw_missed = true;
    }, faults);
    ASSERT_EQ(result.status, kneectl::RunStatus::completed);
    EXPECT_TRUE(saw_missed) << missed;
    EXPECT_EQ(first, missed <= 5 ? kneectl::FaultCause::none : kneectl::FaultCause::ticks_missed) << missed;
  }
}

}  // namespace
