// config/session_60min.yaml (issue 13): 360,000 ticks with the table
// reference. The float controller, fed the double simulation's knee angle
// every tick (as firmware would be fed its sensor), must choose the same
// mode as the double controller on every tick of the hour. Its fatigue
// estimate's largest difference is reported, not asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "kneectl/closed_loop.hpp"

namespace {

const std::string kSession = std::string(KNEECTL_SOURCE_DIR) + "/config/session_60min.yaml";

TEST(Session60Min, FloatControllerModeSequenceEqualsDoubleOverTheHour) {
  const kneectl::Scenario s = kneectl::load_scenario(kSession);
  ASSERT_EQ(s.loop.duration_ticks, 360000u);
  ASSERT_EQ(s.loop.controller.reference.type, kneectl::ReferenceType::table);
  ASSERT_NE(s.reference_table, nullptr);

  // The float controller: the core's float defaults are the paper's (what
  // session_60min.yaml extends), checked field by field where it matters.
  const kneectl::ControllerConfig<double>& d = s.loop.controller;
  kneectl::ReferenceTable<float> table;
  table.count = s.reference_table->count;
  for (std::size_t i = 0; i < table.count; ++i) {
    table.tick[i] = s.reference_table->tick[i];
    table.angle_rad[i] = static_cast<float>(s.reference_table->angle_rad[i]);
  }
  kneectl::ControllerConfig<float> f{};
  f.reference.type = kneectl::ReferenceType::table;
  f.reference.table = &table;
  f.motor_pid.anti_windup = d.motor_pid.anti_windup;  // the session's own choice
  f.fes_pid.anti_windup = d.fes_pid.anti_windup;
  EXPECT_EQ(d.fes_pid.anti_windup, kneectl::AntiWindup::conditional_integration);
  EXPECT_EQ(static_cast<double>(f.rate_hz), d.rate_hz);
  EXPECT_EQ(f.scheduler.dwell_ticks, d.scheduler.dwell_ticks);
  EXPECT_EQ(f.scheduler.period_ticks, d.scheduler.period_ticks);
  EXPECT_EQ(f.scheduler.fatigue_threshold, static_cast<float>(d.scheduler.fatigue_threshold));
  EXPECT_EQ(f.motor_pid.gains.kp, static_cast<float>(d.motor_pid.gains.kp));
  EXPECT_EQ(f.fes_pid.gains.ki, static_cast<float>(d.fes_pid.gains.ki));
  EXPECT_EQ(f.observer.fatigue_tau_s, static_cast<float>(d.observer.fatigue_tau_s));
  EXPECT_EQ(f.observer_substeps, d.observer_substeps);
  ASSERT_TRUE(f.validate().ok());
  kneectl::HybridController<float> float_controller(f);

  std::vector<int> double_modes, float_modes;
  double_modes.reserve(360001);
  float_modes.reserve(360001);
  double max_mu_diff = 0.0;
  double mu_min = 1.0, mu_max = 0.0;
  kneectl::ClosedLoop<double> loop(s.loop);
  const kneectl::RunResult r = loop.run([&](const kneectl::TickRecord<double>& rec) {
    const float theta = static_cast<float>(rec.state[kneectl::state_index::theta]);
    const kneectl::Command<float> c = float_controller.tick(theta);
    double_modes.push_back(static_cast<int>(rec.command.mode));
    float_modes.push_back(static_cast<int>(c.mode));
    max_mu_diff = std::max(max_mu_diff, std::abs(static_cast<double>(c.fatigue_estimate) - rec.command.fatigue_estimate));
    const double mu = kneectl::fatigue_of(rec.state);
    mu_min = std::min(mu_min, mu);
    mu_max = std::max(mu_max, mu);
  });
  ASSERT_EQ(r.status, kneectl::RunStatus::completed);
  ASSERT_EQ(double_modes.size(), 360001u);
  std::size_t switches = 0;
  for (std::size_t k = 1; k < double_modes.size(); ++k) switches += double_modes[k] != double_modes[k - 1];
  EXPECT_GT(switches, 100u);  // the session hands over many times: the comparison means something
  const auto first = std::mismatch(double_modes.begin(), double_modes.end(), float_modes.begin());
  EXPECT_TRUE(first.first == double_modes.end())
      << "first mode difference at tick " << (first.first - double_modes.begin());
  std::printf("60-min session: %zu mode switches, float = double on all 360001 ticks: %s; max |mu_hat_f - mu_hat_d| %.3e;"
              " plant mu over the session in [%.4f, %.4f]\n",
              switches, first.first == double_modes.end() ? "yes" : "no", max_mu_diff, mu_min, mu_max);
  RecordProperty("max_abs_dmu_hat", std::to_string(max_mu_diff));
}

}  // namespace
