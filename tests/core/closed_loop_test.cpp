// The paper scenario through the closed loop (spec §6, §8): the reference
// run's switch ticks and the RMS band, in double and in float.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace {

struct Summary {
  std::vector<std::uint64_t> switch_ticks;
  std::vector<kneectl::Mode> modes;  // one per tick
  double rms_deg = 0.0;
  std::uint64_t rows = 0;
  kneectl::RunStatus status{};
};

template <typename Scalar>
Summary run_paper(kneectl::ClosedLoopConfig<Scalar> cfg = {}) {
  kneectl::ClosedLoop<Scalar> loop(cfg);
  Summary s;
  double sum_sq = 0.0;
  kneectl::Mode previous = kneectl::Mode::fes;
  const auto result = loop.run([&](const kneectl::TickRecord<Scalar>& r) {
    const double e_deg = static_cast<double>(r.command.error_rad) * 180.0 / std::numbers::pi;
    sum_sq += e_deg * e_deg;
    if (r.tick > 0 && r.command.mode != previous) s.switch_ticks.push_back(r.tick);
    previous = r.command.mode;
    s.modes.push_back(r.command.mode);
    ++s.rows;
  });
  s.status = result.status;
  s.rms_deg = std::sqrt(sum_sq / static_cast<double>(s.rows));
  return s;
}

TEST(ClosedLoop, PaperScenarioSwitchesAtTheSpecTicks) {
  const Summary s = run_paper<double>();
  ASSERT_EQ(s.status, kneectl::RunStatus::completed);
  EXPECT_EQ(s.rows, 10001u);
  // spec §8, "The reference run's mode changes, as tick indices".
  const std::vector<std::uint64_t> spec_ticks{2762, 3000, 4000, 6000, 7000, 9000, 10000};
  EXPECT_EQ(s.switch_ticks, spec_ticks);
  EXPECT_EQ(s.modes.front(), kneectl::Mode::fes);
  EXPECT_EQ(s.modes.back(), kneectl::Mode::motor);
  EXPECT_LE(s.rms_deg, 1.0) << "RMS " << s.rms_deg << " deg";
}

TEST(ClosedLoop, FloatFollowsTheSameModesAndRmsAsDouble) {
  const Summary d = run_paper<double>();
  const Summary f = run_paper<float>();
  ASSERT_EQ(f.status, kneectl::RunStatus::completed);
  EXPECT_EQ(f.modes, d.modes);
  EXPECT_NEAR(f.rms_deg, d.rms_deg, 0.05);
}

TEST(ClosedLoop, RecordsEveryTickWithConsistentTimeAndTorques) {
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.duration_ticks = 500;
  kneectl::ClosedLoop<double> loop(cfg);
  std::uint64_t expected_tick = 0;
  const auto result = loop.run([&](const kneectl::TickRecord<double>& r) {
    EXPECT_EQ(r.tick, expected_tick);
    EXPECT_EQ(r.t_s, static_cast<double>(expected_tick) / 100.0);
    const auto tq = loop.plant().torques(r.state);
    EXPECT_EQ(r.torques.gravity_Nm, tq.gravity_Nm);
    EXPECT_EQ(r.torques.fes_Nm, tq.fes_Nm);
    if (r.command.mode == kneectl::Mode::fes) {
      EXPECT_EQ(r.command.motor_torque_Nm, 0.0);
    }
    ++expected_tick;
  });
  EXPECT_EQ(result.ticks_recorded, 501u);
  EXPECT_EQ(expected_tick, 501u);
}

TEST(ClosedLoop, StopsAtTheFirstNonFiniteState) {
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.initial_state[kneectl::state_index::omega] = std::numeric_limits<double>::infinity();
  kneectl::ClosedLoop<double> loop(cfg);
  std::uint64_t rows = 0;
  const auto result = loop.run([&](const kneectl::TickRecord<double>&) { ++rows; });
  EXPECT_EQ(result.status, kneectl::RunStatus::non_finite_state);
  EXPECT_EQ(result.failed_tick, 0u);
  EXPECT_EQ(rows, 0u);
}

TEST(ClosedLoop, FatigueSourcePlantGivesTheSameRunWithNominalParameters) {
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.fatigue_source = kneectl::FatigueSource::plant;
  EXPECT_EQ(run_paper<double>(cfg).switch_ticks, run_paper<double>().switch_ticks);
}

TEST(ClosedLoop, RobotOnlyHoldsTheKneeAndSparesTheMuscle) {
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.controller.scheduler.type = kneectl::SchedulerType::robot_only;
  kneectl::ClosedLoop<double> loop(cfg);
  double min_fatigue = 1.0;
  const auto result = loop.run([&](const kneectl::TickRecord<double>& r) {
    EXPECT_EQ(r.command.mode, kneectl::Mode::motor);
    EXPECT_EQ(r.command.u_fes, 0.0);
    min_fatigue = std::min(min_fatigue, kneectl::fatigue_of(r.state));
  });
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(min_fatigue, 1.0);
}

}  // namespace
