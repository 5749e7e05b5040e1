// Issue 22's targets on the paper scenario (config/paper.yaml) through the
// loader, ClosedLoop and the FaultInjector knee_sim uses: an electrode error
// while FES holds the knee, under motor_takes_over and under all_off, and the
// stimulation: block's keys. The numbers are the targets, not this
// run's output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/fault_injection.hpp"
#include "kneectl/closed_loop.hpp"

namespace {

constexpr double kRadToDeg = 180.0 / 3.141592653589793;
const std::string kPaper = std::string(KNEECTL_SOURCE_DIR) + "/config/paper.yaml";

struct SimRun {
  std::vector<kneectl::TickRecord<double>> rows;
};

SimRun run(const std::vector<kneectl::Override>& overrides) {
  const kneectl::Scenario s = kneectl::load_scenario(kPaper, overrides);
  kneectl::ClosedLoop<double> loop(s.loop);
  kneectl::FaultInjector faults(s.faults);
  kneectl::Rk4Stepper<double> rk4{s.loop.substeps};
  SimRun r;
  r.rows.reserve(s.loop.duration_ticks + 1);
  const auto result = loop.run(rk4, [&r](const kneectl::TickRecord<double>& t) { r.rows.push_back(t); }, faults);
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  return r;
}

struct Outcome {
  double max_abs_error_deg_2s = 0;  // in the 2 s after the fault
  double max_below_target_deg = 0;  // from the fault to the end of the run
  bool zero_current_from_fault = true;
  bool degraded_from_fault = true;
  kneectl::Mode mode_before{};
};

Outcome after_fault(const SimRun& r, std::size_t fault_tick) {
  Outcome o;
  o.mode_before = r.rows[fault_tick - 1].command.mode;
  for (std::size_t k = fault_tick; k < r.rows.size(); ++k) {
    const auto& c = r.rows[k].command;
    const double error_deg = c.error_rad * kRadToDeg;  // r − θ: positive = below the target
    if (k < fault_tick + 200) o.max_abs_error_deg_2s = std::max(o.max_abs_error_deg_2s, std::abs(error_deg));
    o.max_below_target_deg = std::max(o.max_below_target_deg, error_deg);
    if (c.current_mA != 0.0) o.zero_current_from_fault = false;
    if ((c.status & kneectl::status::degraded) == 0) o.degraded_from_fault = false;
  }
  return o;
}

void expect_targets(double fault_s) {
  const SimRun r = run({{"faults.stimulator.electrode_error_at_s", std::to_string(fault_s)}, {"simulation.duration_s", std::to_string(fault_s + 10)}});
  const auto k = static_cast<std::size_t>(std::lround(fault_s * 100));
  const Outcome o = after_fault(r, k);
  EXPECT_LE(o.max_abs_error_deg_2s, 2.0) << fault_s;
  EXPECT_LE(o.max_below_target_deg, 2.0) << fault_s;
  EXPECT_TRUE(o.zero_current_from_fault) << fault_s;
  EXPECT_TRUE(o.degraded_from_fault) << fault_s;
  for (std::size_t i = k; i < r.rows.size(); ++i) ASSERT_EQ(r.rows[i].command.mode, kneectl::Mode::motor) << i;
  std::printf("electrode error at %g s (mode before: %s): max |error| in 2 s %.3f deg, most below target %.3f deg\n",
              fault_s, o.mode_before == kneectl::Mode::fes ? "FES" : "motor", o.max_abs_error_deg_2s,
              o.max_below_target_deg);
}

TEST(StimulatorTakeover, ElectrodeErrorAt45sMeetsTheTargets) { expect_targets(45.0); }

// In the paper run the motor drives from 40 s to 60 s; FES holds the knee
// from 60 s to 70 s. This is the hand-over that matters.
TEST(StimulatorTakeover, ElectrodeErrorAt65sWhileFesHoldsMeetsTheTargets) {
  const SimRun before = run({{"simulation.duration_s", "65"}});
  ASSERT_EQ(before.rows.back().command.mode, kneectl::Mode::fes);
  ASSERT_GT(before.rows.back().command.current_mA, 20.0);
  expect_targets(65.0);
}

TEST(StimulatorTakeover, AllOffDropsTheKnee) {
  const SimRun r = run({{"faults.stimulator.electrode_error_at_s", "65"},
                     {"controller.safety.on_stimulator_fault", "all_off"},
                     {"simulation.duration_s", "70"}});
  const Outcome o = after_fault(r, 6500);
  EXPECT_GT(o.max_below_target_deg, 20.0);  // the knee falls toward hanging
  EXPECT_TRUE(o.zero_current_from_fault);
  EXPECT_EQ(r.rows[6500].command.fault, kneectl::FaultCause::stimulator);
  EXPECT_EQ(r.rows[6500].command.motor_torque_Nm, 0.0);
  std::printf("all_off: the knee ends %.1f deg below the target\n", o.max_below_target_deg);
}

TEST(StimulatorTakeover, LinkLostAlsoTakesOver) {
  const SimRun r = run({{"faults.stimulator.link_lost_at_s", "65"}, {"simulation.duration_s", "68"}});
  const Outcome o = after_fault(r, 6500);
  EXPECT_LE(o.max_abs_error_deg_2s, 2.0);
  EXPECT_TRUE(o.zero_current_from_fault);
}

std::string load_error(const std::vector<kneectl::Override>& overrides) {
  try {
    static_cast<void>(kneectl::load_scenario(kPaper, overrides));
  } catch (const kneectl::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(StimulationKeys, ACapThatBreaksALimitIsRefusedNamingTheKey) {
  EXPECT_NE(load_error({{"stimulation.pulse_width_us", "500"}}).find("stimulation.max_charge_per_phase_uC"),
            std::string::npos);
  EXPECT_NE(load_error({{"stimulation.electrode_area_cm2", "5"}}).find("stimulation.max_rms_current_density_mA_cm2"),
            std::string::npos);
  EXPECT_NE(load_error({{"stimulation.channel", "9"}}).find("stimulation.channel"), std::string::npos);
  EXPECT_NE(load_error({{"stimulation.frequency_hz", "1500"}}).find("stimulation.frequency_hz"), std::string::npos);
  EXPECT_NE(load_error({{"controller.safety.on_stimulator_fault", "maybe"}}).find("controller.safety.on_stimulator_fault"),
            std::string::npos);
  EXPECT_EQ(load_error({{"stimulation.pulse_width_us", "400"}}), "");  // 100 mA x 400 us = 40 uC: allowed
}

TEST(StimulationKeys, DefaultsBindNothingInThePaperRun) {
  const SimRun r = run({});
  for (const auto& t : r.rows) {
    ASSERT_EQ(t.command.status & (kneectl::status::pulse_limited | kneectl::status::current_rate_limited), 0u);
  }
}

}  // namespace
