// kneectl_options (kneectl_init_with_options): the C API reaches the PID
// options, the blend hand-over with feed-forward, the hysteresis scheduler,
// the controller's model and the estimator. Each run drives the same
// KneePlant<float> as ClosedLoop<float> does and must give the C++ run's
// commands bit for bit (same float operations, same host); the defaults must
// give kneectl_init()'s run. Also: every option field is named in errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "kneectl/closed_loop.hpp"
#include "kneectl/kneectl.h"

namespace {

using Scalar = float;

struct Tick {
  float motor_torque_Nm;
  float u_fes;
  float fatigue_estimate;
  std::uint32_t mode;
  std::uint32_t status;
  std::uint32_t fault;
};

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(const std::vector<Tick>& c, const std::vector<Tick>& cpp) {
  ASSERT_EQ(c.size(), cpp.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    ASSERT_TRUE(same_bits(c[k].motor_torque_Nm, cpp[k].motor_torque_Nm)) << "tick " << k;
    ASSERT_TRUE(same_bits(c[k].u_fes, cpp[k].u_fes)) << "tick " << k;
    ASSERT_TRUE(same_bits(c[k].fatigue_estimate, cpp[k].fatigue_estimate)) << "tick " << k;
    ASSERT_EQ(c[k].mode, cpp[k].mode) << "tick " << k;
    ASSERT_EQ(c[k].status, cpp[k].status) << "tick " << k;
    ASSERT_EQ(c[k].fault, cpp[k].fault) << "tick " << k;
  }
}

// The C++ reference: ClosedLoop<float> on the paper scenario with `controller`.
std::vector<Tick> run_cpp(const kneectl::ControllerConfig<Scalar>& controller) {
  kneectl::ClosedLoopConfig<Scalar> config{};
  config.controller = controller;
  kneectl::ClosedLoop<Scalar> loop(config);
  std::vector<Tick> out;
  const kneectl::RunResult r = loop.run([&](const kneectl::TickRecord<Scalar>& rec) {
    out.push_back({rec.command.motor_torque_Nm, rec.command.u_fes, rec.command.fatigue_estimate,
                   static_cast<std::uint32_t>(rec.command.mode), rec.command.status,
                   static_cast<std::uint32_t>(rec.command.fault)});
  });
  EXPECT_EQ(r.status, kneectl::RunStatus::completed);
  return out;
}

// The same scenario through the C API: θ in, commands out, the plant stepped
// as ClosedLoop::run steps it.
std::vector<Tick> run_c(const kneectl_controller& initialised, double* max_abs_error_after_ramp_deg = nullptr) {
  kneectl_controller ctrl = initialised;
  const kneectl::ClosedLoopConfig<Scalar> config{};
  const kneectl::KneePlant<Scalar> plant(config.plant);
  const kneectl::Rk4Stepper<Scalar> stepper{config.substeps};
  const Scalar dt_s = Scalar(1) / config.controller.rate_hz;
  kneectl::PlantState<Scalar> x = config.initial_state;
  std::vector<Tick> out;
  double max_error = 0.0;
  for (std::uint64_t k = 0; k <= config.duration_ticks; ++k) {
    kneectl_command cmd{};
    EXPECT_EQ(kneectl_tick(&ctrl, x[kneectl::state_index::theta], &cmd), KNEECTL_OK);
    out.push_back({cmd.motor_torque_Nm, cmd.u_fes, cmd.fatigue_estimate, cmd.mode, cmd.status, cmd.fault});
    if (k >= 500) max_error = std::max(max_error, std::abs(double(cmd.error_rad)) * 180.0 / std::numbers::pi);
    if (k == config.duration_ticks) break;
    stepper.advance(plant, x, kneectl::PlantInput<Scalar>{cmd.motor_torque_Nm, cmd.u_fes}, dt_s);
  }
  if (max_abs_error_after_ramp_deg != nullptr) *max_abs_error_after_ramp_deg = max_error;
  return out;
}

kneectl_params paper_params() {
  kneectl_params p;
  kneectl_default_params(&p);
  return p;
}

kneectl_options default_options() {
  kneectl_options o;
  kneectl_default_options(&o);
  return o;
}

TEST(CapiOptions, DefaultsAreKneectlInit) {
  const kneectl_params p = paper_params();
  const kneectl_options o = default_options();
  kneectl_controller plain{}, with{};
  ASSERT_EQ(kneectl_init(&plain, &p), KNEECTL_OK);
  ASSERT_EQ(kneectl_init_with_options(&with, &p, &o), KNEECTL_OK);
  expect_same(run_c(with), run_c(plain));
  expect_same(run_c(with), run_cpp(kneectl::ControllerConfig<Scalar>{}));
}

// config/smooth_handover.yaml's controller, in float, from C.
TEST(CapiOptions, BlendWithFeedforwardIsTheCppBlend) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  o.handover_type = KNEECTL_HANDOVER_BLEND;
  o.feedforward = 1u;
  o.preactivate_s = 0.5f;
  o.fade_s = 0.5f;
  kneectl_controller ctrl{};
  ASSERT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_OK);
  kneectl::ControllerConfig<Scalar> c{};
  c.handover.type = kneectl::HandoverType::blend;
  c.handover.feedforward = true;
  c.handover.preactivate_s = 0.5f;
  c.handover.fade_s = 0.5f;
  double max_error_deg = 0.0;
  expect_same(run_c(ctrl, &max_error_deg), run_cpp(c));
  EXPECT_LE(max_error_deg, 1.0);  // issue 12's figure holds from C too (the paper controller: 6.6)
}

TEST(CapiOptions, PidOptionsReachBothLoops) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  o.motor_pid.anti_windup = KNEECTL_ANTI_WINDUP_BACK_CALCULATION;
  o.motor_pid.derivative_filter_tau_s = 0.02f;
  o.motor_pid.integral_min = -20.0f;
  o.motor_pid.integral_max = 20.0f;
  o.fes_pid.anti_windup = KNEECTL_ANTI_WINDUP_CONDITIONAL_INTEGRATION;
  o.fes_pid.derivative_on = KNEECTL_DERIVATIVE_ON_MEASUREMENT;
  o.fes_pid.tracking_time_constant_s = 0.5f;
  kneectl_controller ctrl{};
  ASSERT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_OK);
  kneectl::ControllerConfig<Scalar> c{};
  c.motor_pid.anti_windup = kneectl::AntiWindup::back_calculation;
  c.motor_pid.derivative_filter_tau_s = 0.02f;
  c.motor_pid.integral_min = -20.0f;
  c.motor_pid.integral_max = 20.0f;
  c.fes_pid.anti_windup = kneectl::AntiWindup::conditional_integration;
  c.fes_pid.derivative_on = kneectl::DerivativeOn::measurement;
  c.fes_pid.tracking_time_constant_s = 0.5f;
  const std::vector<Tick> from_c = run_c(ctrl);
  expect_same(from_c, run_cpp(c));
  kneectl_controller plain{};
  ASSERT_EQ(kneectl_init(&plain, &p), KNEECTL_OK);
  const std::vector<Tick> paper = run_c(plain);
  bool differs = false;  // the options are not ignored
  for (std::size_t k = 0; k < paper.size() && !differs; ++k)
    differs = !same_bits(paper[k].motor_torque_Nm, from_c[k].motor_torque_Nm) || !same_bits(paper[k].u_fes, from_c[k].u_fes);
  EXPECT_TRUE(differs);
}

TEST(CapiOptions, HysteresisSchedulerWithItsRecoveryThreshold) {
  kneectl_params p = paper_params();
  p.scheduler.type = KNEECTL_SCHEDULER_HYSTERESIS;
  kneectl_options o = default_options();
  o.recovery_threshold = 0.97f;
  kneectl_controller ctrl{};
  ASSERT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_OK);
  kneectl::ControllerConfig<Scalar> c{};
  c.scheduler.type = kneectl::SchedulerType::hysteresis;
  c.scheduler.recovery_threshold = 0.97f;
  const std::vector<Tick> from_c = run_c(ctrl);
  expect_same(from_c, run_cpp(c));
  int returns = 0;
  for (std::size_t k = 1; k < from_c.size(); ++k)
    if (from_c[k].mode == KNEECTL_MODE_FES && from_c[k - 1].mode == KNEECTL_MODE_MOTOR) {
      ++returns;
      EXPECT_GE(from_c[k].fatigue_estimate, 0.97f) << "tick " << k;
    }
  EXPECT_GE(returns, 1);
  // kneectl_init() takes the type too, with the default recovery threshold 0.98.
  kneectl_controller plain{};
  ASSERT_EQ(kneectl_init(&plain, &p), KNEECTL_OK);
  kneectl::ControllerConfig<Scalar> d{};
  d.scheduler.type = kneectl::SchedulerType::hysteresis;
  expect_same(run_c(plain), run_cpp(d));
}

TEST(CapiOptions, EstimatorOptionIsKneectlInitEstimator) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
  kneectl_controller with{}, direct{};
  ASSERT_EQ(kneectl_init_with_options(&with, &p, &o), KNEECTL_OK);
  ASSERT_EQ(kneectl_init_estimator(&direct, &p), KNEECTL_OK);
  expect_same(run_c(with), run_c(direct));
  float sd = std::numeric_limits<float>::quiet_NaN();
  ASSERT_EQ(kneectl_fatigue_std(&with, &sd), KNEECTL_OK);
  EXPECT_TRUE(std::isfinite(sd));
}

struct BadOption {
  const char* field;
  void (*set)(kneectl_params&, kneectl_options&);
};

TEST(CapiOptions, EveryOptionFieldIsNamed) {
  const BadOption cases[] = {
      {"options.recovery_threshold",
       [](kneectl_params& p, kneectl_options& o) {
         p.scheduler.type = KNEECTL_SCHEDULER_HYSTERESIS;
         o.recovery_threshold = 0.9f;  // below fatigue_threshold 0.95
       }},
      {"options.motor_pid.anti_windup", [](kneectl_params&, kneectl_options& o) { o.motor_pid.anti_windup = 3u; }},
      {"options.fes_pid.anti_windup", [](kneectl_params&, kneectl_options& o) { o.fes_pid.anti_windup = 9u; }},
      {"options.motor_pid.derivative_on", [](kneectl_params&, kneectl_options& o) { o.motor_pid.derivative_on = 2u; }},
      {"options.fes_pid.derivative_on", [](kneectl_params&, kneectl_options& o) { o.fes_pid.derivative_on = 2u; }},
      {"options.motor_pid.tracking_time_constant_s",
       [](kneectl_params&, kneectl_options& o) { o.motor_pid.tracking_time_constant_s = -1.0f; }},
      {"options.motor_pid.integral_min", [](kneectl_params&, kneectl_options& o) { o.motor_pid.integral_min = 1.0f; }},
      {"options.fes_pid.integral_max", [](kneectl_params&, kneectl_options& o) { o.fes_pid.integral_max = -1.0f; }},
      {"options.fes_pid.derivative_filter_tau_s",
       [](kneectl_params&, kneectl_options& o) { o.fes_pid.derivative_filter_tau_s = NAN; }},
      {"options.handover_type", [](kneectl_params&, kneectl_options& o) { o.handover_type = 2u; }},
      {"options.preactivate_s", [](kneectl_params&, kneectl_options& o) { o.preactivate_s = -0.1f; }},
      {"options.fade_s", [](kneectl_params&, kneectl_options& o) { o.fade_s = 61.0f; }},
      {"options.fatigue_source", [](kneectl_params&, kneectl_options& o) { o.fatigue_source = 2u; }},
      {"options.model.mass_kg", [](kneectl_params&, kneectl_options& o) { o.model.mass_kg = 0.0f; }},
      {"options.model.inertia_kgm2", [](kneectl_params&, kneectl_options& o) { o.model.inertia_kgm2 = INFINITY; }},
      {"options.model.d4", [](kneectl_params&, kneectl_options& o) { o.model.d4 = NAN; }},
      {"options.model.c2", [](kneectl_params&, kneectl_options& o) { o.model.c2 = NAN; }},
      {"options.estimator.angle_noise_rad",
       [](kneectl_params&, kneectl_options& o) {
         o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
         o.estimator.angle_noise_rad = 0.0f;  // > 0
       }},
      {"options.estimator.initial_strength_std",
       [](kneectl_params&, kneectl_options& o) {
         o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
         o.estimator.initial_strength_std = -1.0f;
       }},
      {"options.estimator.fatigue_noise_per_sqrt_s",
       [](kneectl_params&, kneectl_options& o) {
         o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
         o.estimator.fatigue_noise_per_sqrt_s = NAN;
       }},
      {"options.estimator.disturbance_noise_Nm_per_sqrt_s",
       [](kneectl_params&, kneectl_options& o) {
         o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
         o.estimator.disturbance_noise_Nm_per_sqrt_s = -0.1f;
       }},
      {"rate_hz", [](kneectl_params& p, kneectl_options&) { p.rate_hz = 0.0f; }},  // params keep their paths
  };
  for (const BadOption& bc : cases) {
    kneectl_params p = paper_params();
    kneectl_options o = default_options();
    bc.set(p, o);
    const char* field = nullptr;
    const char* expected = nullptr;
    EXPECT_EQ(kneectl_validate_options(&p, &o, &field, &expected), KNEECTL_ERROR_INVALID_PARAMS) << bc.field;
    ASSERT_NE(field, nullptr) << bc.field;
    EXPECT_STREQ(field, bc.field);
    EXPECT_TRUE(expected != nullptr && std::strlen(expected) > 0) << bc.field;
    kneectl_controller ctrl{};
    EXPECT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_ERROR_INVALID_PARAMS) << bc.field;
    kneectl_command cmd{};
    EXPECT_EQ(kneectl_tick(&ctrl, 0.0f, &cmd), KNEECTL_ERROR_NOT_INITIALIZED) << bc.field;
  }
}

// Issue 24: the estimator's tuning from C. The defaults are the C++ ones,
// field by field (kneectl.h's list), and tuned options run the C++ estimator
// with the same tuning, bit for bit.
TEST(CapiOptions, EstimatorOptionsDefaultToTheCppTuning) {
  const kneectl_options o = default_options();
  const kneectl::FatigueEstimatorConfig<float> cpp{};
#define KNEECTL_EXPECT_DEFAULT(type, name) EXPECT_TRUE(same_bits(o.estimator.name, cpp.name)) << #name;
  KNEECTL_ESTIMATOR_OPTIONS_FIELDS(KNEECTL_EXPECT_DEFAULT)
#undef KNEECTL_EXPECT_DEFAULT
}

TEST(CapiOptions, EstimatorTuningReachesTheEstimator) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
  kneectl_controller defaults{};
  ASSERT_EQ(kneectl_init_with_options(&defaults, &p, &o), KNEECTL_OK);
  o.estimator.angle_noise_rad = 0.004f;
  o.estimator.torque_noise_Nm_sqrt_s = 0.8f;
  o.estimator.fatigue_noise_per_sqrt_s = 0.2f;
  o.estimator.initial_strength_std = 0.1f;
  o.estimator.disturbance_noise_Nm_per_sqrt_s = 0.5f;  // carried, whatever the filter makes of it
  kneectl_controller tuned{};
  ASSERT_EQ(kneectl_init_with_options(&tuned, &p, &o), KNEECTL_OK);
  kneectl::ControllerConfig<Scalar> c{};
  c.estimator.enabled = true;
  c.estimator.angle_noise_rad = 0.004f;
  c.estimator.torque_noise_Nm_sqrt_s = 0.8f;
  c.estimator.fatigue_noise_per_sqrt_s = 0.2f;
  c.estimator.initial_strength_std = 0.1f;
  c.estimator.disturbance_noise_Nm_per_sqrt_s = 0.5f;
  c.model.muscle.dynamics = c.observer;  // the C API's one muscle model
  const std::vector<Tick> with_tuning = run_c(tuned);
  expect_same(with_tuning, run_cpp(c));
  // On the paper run the model is the plant, so μ̂ is the same with any
  // tuning (no innovation); its σ is the tuning's.
  kneectl_command cmd{};
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(kneectl_tick(&tuned, 0.0f, &cmd), KNEECTL_OK);
    ASSERT_EQ(kneectl_tick(&defaults, 0.0f, &cmd), KNEECTL_OK);
  }
  float sd_tuned = 0.0f, sd_defaults = 0.0f;
  ASSERT_EQ(kneectl_fatigue_std(&tuned, &sd_tuned), KNEECTL_OK);
  ASSERT_EQ(kneectl_fatigue_std(&defaults, &sd_defaults), KNEECTL_OK);
  EXPECT_NE(sd_tuned, sd_defaults) << "the tuning changed nothing";
}

// API v4: a v3 caller's options (140 B, before the estimator's) are refused
// by their size, never read short.
TEST(CapiOptions, ApiV3OptionsSizeIsRefused) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  EXPECT_EQ(sizeof(kneectl_options), 172u);
  o.struct_size = 140u;
  const char* field = nullptr;
  EXPECT_EQ(kneectl_validate_options(&p, &o, &field, nullptr), KNEECTL_ERROR_STRUCT_SIZE);
  EXPECT_STREQ(field, "options.struct_size");
}

TEST(CapiOptions, StructSizeAndNullAreRefused) {
  const kneectl_params p = paper_params();
  kneectl_options o = default_options();
  EXPECT_EQ(o.struct_size, sizeof(kneectl_options));
  kneectl_controller ctrl{};
  EXPECT_EQ(kneectl_init_with_options(nullptr, &p, &o), KNEECTL_ERROR_NULL);
  EXPECT_EQ(kneectl_init_with_options(&ctrl, nullptr, &o), KNEECTL_ERROR_NULL);
  EXPECT_EQ(kneectl_init_with_options(&ctrl, &p, nullptr), KNEECTL_ERROR_NULL);
  EXPECT_EQ(kneectl_validate_options(&p, nullptr, nullptr, nullptr), KNEECTL_ERROR_NULL);
  o.struct_size -= 4u;
  const char* field = nullptr;
  EXPECT_EQ(kneectl_validate_options(&p, &o, &field, nullptr), KNEECTL_ERROR_STRUCT_SIZE);
  EXPECT_STREQ(field, "options.struct_size");
  EXPECT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_ERROR_STRUCT_SIZE);
  // kneectl_init() and hysteresis: the default recovery threshold 0.98 must lie above μ_th.
  kneectl_params h = paper_params();
  h.scheduler.type = KNEECTL_SCHEDULER_HYSTERESIS;
  h.scheduler.fatigue_threshold = 0.99f;
  EXPECT_EQ(kneectl_validate_params(&h, &field, nullptr), KNEECTL_ERROR_INVALID_PARAMS);
  EXPECT_STREQ(field, "options.recovery_threshold");
}

}  // namespace
