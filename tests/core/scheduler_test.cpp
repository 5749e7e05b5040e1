// PDT scheduler (spec §5) on scripted fatigue sequences.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "kneectl/pdt_scheduler.hpp"

namespace {

using kneectl::Mode;
using kneectl::PdtScheduler;
using kneectl::SchedulerConfig;
using kneectl::SchedulerState;
using kneectl::SchedulerType;

// The paper's stage: 10 s dwell then 20 s period at 100 Hz.
SchedulerConfig<double> paper() { return SchedulerConfig<double>{}; }

struct Switch {
  std::uint64_t tick;
  Mode to;
};

// Runs ticks 0 … last with fatigue(k) and lists every mode change, starting
// from the scheduler's initial mode.
template <typename Fatigue>
std::vector<Switch> switches(const SchedulerConfig<double>& c, std::uint64_t last, Fatigue fatigue) {
  const PdtScheduler<double> s(c);
  SchedulerState state{};
  Mode mode = s.initial_mode();
  std::vector<Switch> out;
  for (std::uint64_t k = 0; k <= last; ++k) {
    const auto d = s.decide(state, k, fatigue(k));
    if (d.mode != mode) out.push_back({k, d.mode});
    mode = d.mode;
  }
  return out;
}

void expect_switches(const std::vector<Switch>& got, const std::vector<Switch>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].tick, want[i].tick) << "switch " << i;
    EXPECT_EQ(got[i].to, want[i].to) << "switch " << i;
  }
}

TEST(PdtScheduler, FreshMuscleStaysOnFes) {
  expect_switches(switches(paper(), 10000, [](std::uint64_t) { return 1.0; }), {});
}

TEST(PdtScheduler, DwellForcesFesEvenWhenTired) {
  // Tired from the start: FES for each dwell, motor for each period.
  expect_switches(switches(paper(), 10000, [](std::uint64_t) { return 0.5; }),
                  {{1000, Mode::motor}, {3000, Mode::fes}, {4000, Mode::motor}, {6000, Mode::fes},
                   {7000, Mode::motor}, {9000, Mode::fes}, {10000, Mode::motor}});
}

TEST(PdtScheduler, LatchHoldsTheMotorUntilTheStageEnds) {
  // Fatigue dips below 0.95 at tick 2762 only, then recovers: the motor stays
  // latched to tick 2999 and FES returns at the stage boundary.
  expect_switches(switches(paper(), 3500, [](std::uint64_t k) { return k == 2762 ? 0.949 : 0.96; }),
                  {{2762, Mode::motor}, {3000, Mode::fes}});
}

TEST(PdtScheduler, ThresholdIsStrict) {
  expect_switches(switches(paper(), 2999, [](std::uint64_t) { return 0.95; }), {});
  expect_switches(switches(paper(), 2999, [](std::uint64_t) { return 0.95 - 1e-12; }), {{1000, Mode::motor}});
}

TEST(PdtScheduler, FatigueDuringTheDwellIsIgnored) {
  // Below threshold only during stage 1's dwell (3000–3999): no switch there,
  // and the period sees a fresh muscle.
  expect_switches(
      switches(paper(), 5999, [](std::uint64_t k) { return (k >= 3000 && k < 4000) ? 0.1 : 1.0; }), {});
}

TEST(PdtScheduler, ReportsStageIndexAndLastTick) {
  const PdtScheduler<double> s(paper());
  SchedulerState st{};
  EXPECT_EQ(s.decide(st, 0, 1.0).stage, 0u);
  EXPECT_EQ(s.decide(st, 2999, 1.0).stage, 0u);
  EXPECT_EQ(s.decide(st, 3000, 1.0).stage, 1u);
  EXPECT_EQ(s.decide(st, 9999, 1.0).stage, 3u);
  // The last tick of the paper scenario (10000 = 3·3000 + 1000) is the first
  // tick of the fourth stage's period (p = 3, counting from 0): a tired
  // muscle hands over right there.
  const auto last = s.decide(st, 10000, 0.94);
  EXPECT_EQ(last.stage, 3u);
  EXPECT_EQ(last.mode, Mode::motor);
}

TEST(PdtScheduler, ZeroDwellLatchStillEndsAtTheStage) {
  SchedulerConfig<double> c{};
  c.dwell_ticks = 0;
  c.period_ticks = 10;
  // Tired at tick 3 only; the latch must end at tick 10.
  expect_switches(switches(c, 25, [](std::uint64_t k) { return k == 3 ? 0.0 : 1.0; }),
                  {{3, Mode::motor}, {10, Mode::fes}});
}

TEST(PdtScheduler, NanEstimateHandsTheKneeToTheMotor) {
  expect_switches(switches(paper(), 1500, [](std::uint64_t k) {
                    return k == 1200 ? std::numeric_limits<double>::quiet_NaN() : 1.0;
                  }),
                  {{1200, Mode::motor}});
}

TEST(PdtScheduler, FesOnlyAndRobotOnly) {
  SchedulerConfig<double> c{};
  c.type = SchedulerType::fes_only;
  expect_switches(switches(c, 10000, [](std::uint64_t) { return 0.1; }), {});
  EXPECT_EQ(PdtScheduler<double>(c).initial_mode(), Mode::fes);
  c.type = SchedulerType::robot_only;
  expect_switches(switches(c, 10000, [](std::uint64_t) { return 1.0; }), {});
  EXPECT_EQ(PdtScheduler<double>(c).initial_mode(), Mode::motor);
  SchedulerState st{};
  EXPECT_EQ(PdtScheduler<double>(c).decide(st, 5000, 1.0).stage, 0u);
}

TEST(PdtScheduler, ValidateRejectsZeroPeriodAndBadThreshold) {
  SchedulerConfig<double> c{};
  EXPECT_TRUE(c.validate().ok());
  c.period_ticks = 0;
  EXPECT_STREQ(c.validate().field, "period_ticks");  // the member; the loader names period_s
  c = {};
  c.fatigue_threshold = 1.5;
  EXPECT_STREQ(c.validate().field, "fatigue_threshold");
}

SchedulerConfig<double> hysteresis() {
  SchedulerConfig<double> c{};
  c.type = SchedulerType::hysteresis;
  c.fatigue_threshold = 0.95;
  c.recovery_threshold = 0.98;
  return c;
}

// A triangle wave: μ falls 0.001 per tick from 0.9995 to 0.9005 and climbs
// back; the half-step offset keeps every value clear of the thresholds.
double triangle(std::uint64_t k) {
  const std::uint64_t phase = k % 200;
  return phase < 100 ? 0.9995 - 0.001 * double(phase) : 0.9005 + 0.001 * double(phase - 100);
}

TEST(HysteresisScheduler, SwitchesOnFatigueAndReturnsOnRecoveryOnly) {
  // Below 0.95 first at phase 50 (0.9495), at or above 0.98 again first at
  // phase 180 (0.9805): the band between the thresholds keeps the actuator
  // that holds the knee, whichever way μ moves through it.
  expect_switches(switches(hysteresis(), 399, triangle),
                  {{50, Mode::motor}, {180, Mode::fes}, {250, Mode::motor}, {380, Mode::fes}});
}

TEST(HysteresisScheduler, HasNoDwellNoStagesAndStartsOnFes) {
  const auto c = hysteresis();
  EXPECT_EQ(PdtScheduler<double>(c).initial_mode(), Mode::fes);
  EXPECT_EQ(PdtScheduler<double>(c).ticks_to_forced_fes(500), 0u);  // no boundary known in advance
  // Tired for good: motor from the first tick, never a forced FES dwell.
  expect_switches(switches(c, 10000, [](std::uint64_t) { return 0.5; }), {{0, Mode::motor}});
  SchedulerState st{};
  EXPECT_EQ(PdtScheduler<double>(c).decide(st, 5000, 1.0).stage, 0u);
}

TEST(HysteresisScheduler, NanNeverStimulates) {
  const PdtScheduler<double> s(hysteresis());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SchedulerState st{};
  EXPECT_EQ(s.decide(st, 0, nan).mode, Mode::motor);  // working muscle: rested
  EXPECT_EQ(s.decide(st, 1, nan).mode, Mode::motor);  // resting muscle: stays resting
  EXPECT_EQ(s.decide(st, 2, 0.99).mode, Mode::fes);
}

TEST(HysteresisScheduler, ValidateNeedsRecoveryAboveFatigueThreshold) {
  auto c = hysteresis();
  EXPECT_TRUE(c.validate().ok());
  c.recovery_threshold = 0.95;  // equal: would chatter
  EXPECT_STREQ(c.validate().field, "recovery_threshold");
  c.recovery_threshold = 1.01;
  EXPECT_STREQ(c.validate().field, "recovery_threshold");
  c.recovery_threshold = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(c.validate().field, "recovery_threshold");
  c = paper();
  c.recovery_threshold = 0.5;  // ignored by pdt
  EXPECT_TRUE(c.validate().ok());
}

}  // namespace
