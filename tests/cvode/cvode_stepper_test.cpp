// CvodeStepper on its own: accuracy over one tick, the activation closed
// form, configuration errors, forced run-time failures and their message,
// statistics across re-inits, and that CVODE never prints.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "sim/cvode_stepper.hpp"
#include "kneectl/closed_loop.hpp"
#include "kneectl/rk4.hpp"

namespace {

using kneectl::CvodeError;
using kneectl::CvodeStepper;
using kneectl::KneePlant;
using kneectl::PlantInput;
using kneectl::PlantParams;
using kneectl::PlantState;
namespace si = kneectl::state_index;

constexpr double tick_s = 0.01;

PlantState<double> fine_rk4(const KneePlant<double>& plant, const PlantState<double>& x, const PlantInput<double>& u,
                            double span_s) {
  // h = 5 µs: RK4's truncation error (~h⁴ per unit time) is below round-off here.
  constexpr std::uint32_t substeps = 2000;
  return kneectl::rk4_integrate(x, span_s, substeps,
                                [&](const PlantState<double>& s) noexcept { return plant.derivative(s, u); });
}

struct Case {
  double theta_rad, omega_rad_s, activation, fatigue, tau_m_Nm, u_fes;
};

TEST(CvodeStepper, OneTickMatchesFineRk4AtSeveralStates) {
  const KneePlant<double> plant(PlantParams<double>{});
  const std::array<Case, 5> cases{{
      {0.0, 0.0, 0.0, 1.0, 0.0, 0.0},
      {0.0, 0.0, 0.0, 1.0, 0.0, 1.0},         // FES step from rest
      {1.0472, -0.3, 0.073, 0.95, 0.0, 0.2},  // holding 60°
      {0.9, 1.5, 0.3, 0.9, 60.0, 0.0},        // motor kick
      {1.52, 0.8, 0.35, 0.9, -3.0, 0.5},      // near the extension stop
  }};
  for (const Case& c : cases) {
    CvodeStepper stepper;  // spec defaults 1e-10 / 1e-12
    PlantState<double> x = kneectl::make_plant_state(c.theta_rad, c.omega_rad_s, c.activation, c.fatigue);
    const PlantInput<double> u{c.tau_m_Nm, c.u_fes};
    const PlantState<double> expected = fine_rk4(plant, x, u, tick_s);
    ASSERT_TRUE(stepper.advance(plant, x, u, tick_s)) << stepper.error_message();
    for (Eigen::Index i = 0; i < 4; ++i) {
      // One tick with rtol 1e-10: the local error is a few rtol·|x|; 1e-9 per unit of scale.
      EXPECT_LE(std::abs(x[i] - expected[i]), 1e-9 * std::max(1.0, std::abs(expected[i])))
          << "component " << i << " cvode " << x[i] << " rk4 " << expected[i];
    }
  }
}

TEST(CvodeStepper, ActivationFollowsItsClosedFormOverManyTicks) {
  // T_a α̇ = u − α with u held: α(t) = u + (α0 − u) e^{−t/T_a}, exact.
  const PlantParams<double> p{};
  const KneePlant<double> plant(p);
  CvodeStepper stepper;
  PlantState<double> x = kneectl::make_plant_state(0.0, 0.0, 0.1, 1.0);
  const PlantInput<double> u{0.0, 0.6};
  double worst = 0.0;
  for (int k = 1; k <= 200; ++k) {
    ASSERT_TRUE(stepper.advance(plant, x, u, tick_s)) << stepper.error_message();
    const double t_s = k * tick_s;
    const double exact = 0.6 + (0.1 - 0.6) * std::exp(-t_s / p.muscle.dynamics.activation_tau_s);
    worst = std::max(worst, std::abs(x[si::activation] - exact));
  }
  EXPECT_LE(worst, 1e-9);
  EXPECT_NEAR(stepper.time_s(), 2.0, 1e-12);
}

TEST(CvodeStepper, RejectsBadConfigurationAtConstruction) {
  static_assert(std::is_base_of_v<std::runtime_error, CvodeError>);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(CvodeStepper(-1e-10, 1e-12), CvodeError);
  EXPECT_THROW(CvodeStepper(nan, 1e-12), CvodeError);
  EXPECT_THROW(CvodeStepper(1e-10, -1.0), CvodeError);
  EXPECT_THROW(CvodeStepper(1e-10, inf), CvodeError);
  EXPECT_THROW(CvodeStepper(1e-10, 1e-12, 0L), CvodeError);
  EXPECT_THROW(CvodeStepper(1e-10, 1e-12, -5L), CvodeError);
  EXPECT_THROW(CvodeStepper(0.0, 0.0), CvodeError);  // no finite error weight anywhere
  try {
    CvodeStepper bad(-2.0, 1e-12);
    FAIL() << "no exception";
  } catch (const CvodeError& e) {
    EXPECT_NE(std::string(e.what()).find("rtol"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CvodeStepper(1e-6, 1e-8, 10000L));
}

struct FailureCase {
  const char* label;
  double rtol, atol;
  std::optional<long> max_steps;
  const char* flag;  // what CVODE must report
};

class CvodeForcedFailure : public ::testing::TestWithParam<FailureCase> {};

TEST_P(CvodeForcedFailure, AdvanceReturnsFalseKeepsStateAndExplains) {
  const FailureCase& fc = GetParam();
  const KneePlant<double> plant(PlantParams<double>{});
  CvodeStepper stepper(fc.rtol, fc.atol, fc.max_steps);
  const PlantState<double> x0 = kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0);
  PlantState<double> x = x0;
  ::testing::internal::CaptureStderr();
  const bool ok = stepper.advance(plant, x, {0.0, 1.0}, tick_s);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(ok);
  EXPECT_TRUE(stepper.failed());
  EXPECT_EQ(x, x0) << "a failed advance must leave the state alone";
  EXPECT_EQ(printed, "") << "CVODE must not print; the caller reports";
  const std::string msg = stepper.error_message();
  EXPECT_NE(msg.find(fc.flag), std::string::npos) << msg;
  EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  // A failed stepper stays failed until reset().
  EXPECT_FALSE(stepper.advance(plant, x, {0.0, 1.0}, tick_s));
  EXPECT_EQ(stepper.stats().reinits, 1);
  stepper.reset();
  EXPECT_FALSE(stepper.failed());
  EXPECT_EQ(stepper.error_message(), "");
}

INSTANTIATE_TEST_SUITE_P(
    AbsurdSettings, CvodeForcedFailure,
    ::testing::Values(FailureCase{"mxstep_1", 1e-10, 1e-12, 1L, "CV_TOO_MUCH_WORK"},
                      FailureCase{"tolerance_1em30", 1e-30, 1e-30, std::nullopt, "CV_TOO_MUCH_ACC"},
                      // Pure relative tolerance on a state with exact zeros (θ = ω = α = 0).
                      FailureCase{"zero_atol_on_zero_state", 1e-10, 0.0, std::nullopt, "CV_ILL_INPUT"}),
    [](const ::testing::TestParamInfo<FailureCase>& param_info) { return std::string(param_info.param.label); });

TEST(CvodeStepper, FailureStopsTheClosedLoopAtTheFirstTick) {
  kneectl::ClosedLoopConfig<double> cfg{};
  kneectl::ClosedLoop<double> loop(cfg);
  CvodeStepper stepper(1e-10, 1e-12, 1L);
  std::uint64_t rows = 0;
  const kneectl::RunResult r = loop.run(stepper, [&rows](const kneectl::TickRecord<double>&) { ++rows; });
  EXPECT_EQ(r.status, kneectl::RunStatus::integrator_failed);
  EXPECT_EQ(r.failed_tick, 1u);
  EXPECT_EQ(rows, 1u);
  EXPECT_NE(stepper.error_message().find("CV_TOO_MUCH_WORK"), std::string::npos);
}

TEST(CvodeStepper, RefusesNonPositiveStepAndNonFiniteState) {
  const KneePlant<double> plant(PlantParams<double>{});
  {
    CvodeStepper stepper;
    PlantState<double> x = kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0);
    EXPECT_FALSE(stepper.advance(plant, x, {}, 0.0));
    EXPECT_NE(stepper.error_message().find("dt_s"), std::string::npos) << stepper.error_message();
  }
  {
    CvodeStepper stepper;
    PlantState<double> x = kneectl::make_plant_state(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 1.0);
    EXPECT_FALSE(stepper.advance(plant, x, {}, tick_s));
    EXPECT_NE(stepper.error_message().find("not finite"), std::string::npos) << stepper.error_message();
  }
}

TEST(CvodeStepper, StatisticsAccumulateAcrossReinitsAndResetClearsThem) {
  // CVODE zeroes its own counters at every CVodeReInit; the stepper must add
  // each tick's work to its totals. So every tick has to increase them.
  const KneePlant<double> plant(PlantParams<double>{});
  CvodeStepper stepper;
  const auto run_ticks = [&](int n) {
    PlantState<double> x = kneectl::make_plant_state(0.2, 0.0, 0.0, 1.0);
    for (int k = 0; k < n; ++k) {
      const kneectl::CvodeStats before = stepper.stats();
      ASSERT_TRUE(stepper.advance(plant, x, {0.5 * k, 0.3}, tick_s)) << stepper.error_message();
      const kneectl::CvodeStats& after = stepper.stats();
      EXPECT_EQ(after.reinits, before.reinits + 1);
      EXPECT_GE(after.steps, before.steps + 1);          // at least one internal step per tick
      EXPECT_GE(after.rhs_evals, before.rhs_evals + 2);  // initial-step estimate + Newton
      EXPECT_GE(after.jac_evals, before.jac_evals + 1);  // fresh history: a Jacobian every tick
      EXPECT_GE(after.linear_setups, before.linear_setups + 1);
      EXPECT_GE(after.nonlinear_iterations, before.nonlinear_iterations + 1);
      EXPECT_GE(after.error_test_failures, before.error_test_failures);
    }
  };
  run_ticks(50);
  const kneectl::CvodeStats after_50 = stepper.stats();
  EXPECT_EQ(after_50.reinits, 50);
  EXPECT_NEAR(stepper.time_s(), 0.5, 1e-12);
  run_ticks(50);
  EXPECT_EQ(stepper.stats().reinits, 100);
  EXPECT_NEAR(stepper.time_s(), 1.0, 1e-12);
  stepper.reset();
  EXPECT_EQ(stepper.stats().steps, 0);
  EXPECT_EQ(stepper.stats().rhs_evals, 0);
  EXPECT_EQ(stepper.stats().reinits, 0);
  EXPECT_EQ(stepper.time_s(), 0.0);
  // From t = 0 again the same ticks cost exactly the same work (deterministic).
  // (The second batch above is not compared with the first: it runs at
  // t = 0.5…1 s, and the different time values change CVODE's round-off.)
  run_ticks(50);
  EXPECT_EQ(stepper.stats().steps, after_50.steps);
  EXPECT_EQ(stepper.stats().rhs_evals, after_50.rhs_evals);
  EXPECT_EQ(stepper.stats().jac_evals, after_50.jac_evals);
  EXPECT_EQ(stepper.stats().error_test_failures, after_50.error_test_failures);
}

TEST(CvodeStepper, MovedStepperKeepsWorkingAndMovedFromRefuses) {
  const KneePlant<double> plant(PlantParams<double>{});
  CvodeStepper a;
  PlantState<double> x = kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0);
  ASSERT_TRUE(a.advance(plant, x, {1.0, 0.2}, tick_s));
  CvodeStepper b(std::move(a));
  EXPECT_TRUE(b.advance(plant, x, {1.0, 0.2}, tick_s));
  EXPECT_EQ(b.stats().reinits, 2);
  EXPECT_NEAR(b.time_s(), 0.02, 1e-15);
  EXPECT_FALSE(a.advance(plant, x, {1.0, 0.2}, tick_s));  // NOLINT(bugprone-use-after-move): documented
  CvodeStepper c(1e-6, 1e-8);
  c = std::move(b);
  EXPECT_EQ(c.stats().reinits, 2);
  EXPECT_EQ(c.rtol(), 1e-10);
}

TEST(CvodeStepper, TightTolerancesRunSilently) {
  // CVODE warns ("t + h = t") near its round-off limit; those must not reach stderr.
  const KneePlant<double> plant(PlantParams<double>{});
  CvodeStepper stepper(1e-14, 1e-16);
  PlantState<double> x = kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0);
  ::testing::internal::CaptureStderr();
  bool ok = true;
  for (int k = 0; k < 100 && ok; ++k) ok = stepper.advance(plant, x, {5.0, 0.4}, tick_s);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(ok) << stepper.error_message();
  EXPECT_EQ(printed, "");
}

}  // namespace
