// The C API under attack (issue 20): a seeded property test that drives the
// paper knee (KneePlant<float>, RK4) through kneectl_tick_sample() with random
// caps, gains and fault damping, and feeds it the sample streams a review used
// to get around the supervisor: repeated counters with a changed angle,
// counters that come and go, over-reported missed ticks, reset and re-init
// while faulted (with valid and with invalid params), NULL samples and ticks
// on a controller that is not initialised. Every tick it asserts:
// - current ≤ cap and |τ| ≤ cap;
// - |Δτ| ≤ rate·dt per elapsed tick while driving (the range cut and the
//   safe state may step toward 0);
// - nothing pushes outward at or past an end of the range of motion;
// - a glitch gives the safe command in the tick it arrives;
// - a latched fault keeps its cause until kneectl_clear_fault() accepts a sample;
// - every error return wrote the safe command.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "kneectl/kneectl.h"
#include "sim/seeded_rng.hpp"
#include "kneectl/closed_loop.hpp"

namespace {

struct Rng {  // src/sim/seeded_rng.hpp's splitmix64 stream
  std::uint64_t s;
  float uniform(float lo, float hi) { return lo + (hi - lo) * static_cast<float>(kneectl::rng::uniform01(s)); }
  std::uint64_t below(std::uint64_t n) { return kneectl::rng::splitmix64(s) % n; }
};

constexpr float kDegToRad = 3.14159265358979f / 180.0f;
constexpr int kScenarios = 300;
constexpr std::uint64_t kTicks = 1200;

struct Counts {
  std::uint64_t ticks = 0, glitches = 0, error_returns = 0, resets_while_faulted = 0, reinits_while_faulted = 0,
                clears = 0, faulted_ticks = 0;
};

bool is_safe(const kneectl_command& c) {
  return c.current_mA == 0.0f && c.u_fes == 0.0f && (c.status & KNEECTL_STATUS_FAULT) != 0u &&
         c.fault != KNEECTL_FAULT_NONE && std::fabs(c.motor_torque_Nm) <= 200.0f;
}

TEST(CapiAdversarial, RandomCapsGainsAndHostileSampleStreamsKeepEveryInvariant) {
  Rng rng{20261218};
  Counts n{};
  for (int scenario = 0; scenario < kScenarios; ++scenario) {
    SCOPED_TRACE("scenario " + std::to_string(scenario));
    kneectl_params p;
    kneectl_default_params(&p);
    p.scheduler.type = static_cast<std::uint32_t>(rng.below(3));
    p.scheduler.dwell_ticks = 300;
    p.scheduler.period_ticks = 400;
    p.motor_pid.kp *= rng.uniform(0.1f, 10.0f);
    p.motor_pid.ki *= rng.uniform(0.0f, 10.0f);
    p.motor_pid.kd *= rng.uniform(0.0f, 10.0f);
    p.fes_pid.kp *= rng.uniform(0.1f, 10.0f);
    p.fes_pid.ki *= rng.uniform(0.0f, 10.0f);
    p.safety.max_current_mA = rng.uniform(20.0f, 130.0f);
    p.safety.max_torque_Nm = rng.uniform(5.0f, 60.0f);
    if (rng.below(2) == 0) p.safety.max_torque_rate_Nm_s = rng.uniform(20.0f, 2000.0f);
    if (rng.below(2) == 0) p.safety.fault_damping_Nm_s_rad = rng.uniform(0.0f, 26.0f);
    if (rng.below(2) == 0) p.safety.max_fault_damping_torque_Nm = rng.uniform(0.5f, 20.0f);  // issue 19's cap
    p.safety.theta_max_rad = rng.uniform(62.0f, 90.0f) * kDegToRad;
    ASSERT_EQ(kneectl_validate_params(&p, nullptr, nullptr), KNEECTL_OK);
    kneectl_params bad = p;
    bad.rate_hz = 1.0f;  // refused: the failed re-init below
    ASSERT_EQ(kneectl_validate_params(&bad, nullptr, nullptr), KNEECTL_ERROR_INVALID_PARAMS);

    static kneectl_controller ctrl;  // static storage: zero at start, as at power-on
    ASSERT_EQ(kneectl_power_on_reset(&ctrl), KNEECTL_OK);
    ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);

    const kneectl::PlantParams<float> plant_params{};
    const kneectl::KneePlant<float> plant(plant_params);
    kneectl::PlantState<float> x = kneectl::make_plant_state(0.0f, 0.0f, 0.0f, 1.0f);
    kneectl::Rk4Stepper<float> stepper{10};
    const float dt_s = 1.0f / p.rate_hz;

    std::uint32_t sequence = 0, last_fresh_sequence = 0;
    float last_fresh_theta = 0.0f;
    // The controller has seen a counter since its last reset or re-init, so
    // the counter checks apply (before that, any counter is a first one).
    bool source_known = false;
    std::uint32_t latched = KNEECTL_FAULT_NONE;
    float previous_torque_Nm = 0.0f;
    float motor_Nm = 0.0f, u = 0.0f;
    for (std::uint64_t k = 0; k < kTicks; ++k) {
      const float theta = x[kneectl::state_index::theta];
      kneectl_sample s{theta, sequence, 1u, 0u, 0u};
      bool glitch = false;
      std::uint32_t elapsed = 1;
      const std::uint64_t pick = rng.below(200);
      switch (pick <= 2 && !source_known ? 200 : pick) {
        case 0:  // a repeated counter with a changed angle
          s.sequence = last_fresh_sequence;
          s.theta_rad = last_fresh_theta + rng.uniform(-1.0f, 1.0f);
          glitch = s.theta_rad != last_fresh_theta;
          break;
        case 1:  // the counter vanishes
          s.has_sequence = 0;
          glitch = true;
          break;
        case 2: {  // more missed ticks than the counter advanced
          s.missed_ticks = 1 + static_cast<std::uint32_t>(rng.below(5));
          glitch = true;
          break;
        }
        case 3: {  // honest missed ticks: the sensor ran on
          const std::uint32_t m = 1 + static_cast<std::uint32_t>(rng.below(3));
          s.missed_ticks = m;
          sequence += m;
          s.sequence = sequence;
          elapsed = m + 1;
          break;
        }
        case 4:  // reset while (maybe) faulted
          if (latched != KNEECTL_FAULT_NONE) ++n.resets_while_faulted;
          ASSERT_EQ(kneectl_reset(&ctrl), KNEECTL_OK);
          previous_torque_Nm = 0.0f;
          source_known = false;
          break;
        case 5:  // re-init, valid or not, while (maybe) faulted
          if (latched != KNEECTL_FAULT_NONE) ++n.reinits_while_faulted;
          if (rng.below(2) == 0) {
            ASSERT_EQ(kneectl_init(&ctrl, &bad), KNEECTL_ERROR_INVALID_PARAMS);
            kneectl_command after{};
            after.current_mA = 52.8f;  // what a caller that ignores the error still holds
            EXPECT_EQ(kneectl_tick_sample(&ctrl, &s, &after), KNEECTL_ERROR_NOT_INITIALIZED);
            ++n.error_returns;
            EXPECT_TRUE(is_safe(after));
            EXPECT_EQ(after.motor_torque_Nm, 0.0f);
            if (latched != KNEECTL_FAULT_NONE) {
              EXPECT_EQ(after.fault, latched);
            }
          }
          ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);
          previous_torque_Nm = 0.0f;
          source_known = false;
          break;
        case 6: {  // a NULL sample: a fault of its own
          kneectl_command c{};
          c.motor_torque_Nm = 30.0f;
          EXPECT_EQ(kneectl_tick_sample(&ctrl, nullptr, &c), KNEECTL_ERROR_NULL);
          ++n.error_returns;
          EXPECT_TRUE(is_safe(c));
          EXPECT_EQ(c.motor_torque_Nm, 0.0f);
          if (latched == KNEECTL_FAULT_NONE) latched = KNEECTL_FAULT_INVALID_CALL;
          EXPECT_EQ(c.fault, latched);
          break;
        }
        case 7:  // a clear on the true angle, with the counter
          if (latched != KNEECTL_FAULT_NONE) {
            uint32_t blocking = 0;
            kneectl_sample clear{theta, sequence, 1u, 0u, 0u};
            if (kneectl_clear_fault(&ctrl, &clear, &blocking) == KNEECTL_OK) {
              latched = KNEECTL_FAULT_NONE;
              ++n.clears;
              last_fresh_sequence = sequence;
              last_fresh_theta = theta;
              ++sequence;
              s.sequence = sequence;
              s.has_sequence = 1u;
            }
          }
          break;
        default:
          break;
      }

      kneectl_command cmd{};
      ASSERT_EQ(kneectl_tick_sample(&ctrl, &s, &cmd), KNEECTL_OK);
      ++n.ticks;
      // The latch: the first cause holds through resets and re-inits.
      if (latched != KNEECTL_FAULT_NONE) {
        ASSERT_EQ(cmd.fault, latched) << "tick " << k;
      }
      if (glitch) {
        ++n.glitches;
        ASSERT_TRUE(is_safe(cmd)) << "tick " << k;
        if (latched == KNEECTL_FAULT_NONE) {
          ASSERT_EQ(cmd.fault, static_cast<std::uint32_t>(KNEECTL_FAULT_SAMPLE_INCONSISTENT)) << "tick " << k;
        }
      }
      if (cmd.fault != KNEECTL_FAULT_NONE) {
        latched = cmd.fault;
        ++n.faulted_ticks;
        ASSERT_TRUE(is_safe(cmd)) << "tick " << k;
        // The damping torque while faulted stays under its own cap, when set.
        if (p.safety.max_fault_damping_torque_Nm > 0.0f) {
          ASSERT_LE(std::fabs(cmd.motor_torque_Nm), p.safety.max_fault_damping_torque_Nm) << "tick " << k;
        }
      }
      // Caps.
      ASSERT_LE(cmd.current_mA, p.safety.max_current_mA) << "tick " << k;
      ASSERT_LE(std::fabs(cmd.motor_torque_Nm), p.safety.max_torque_Nm) << "tick " << k;
      // Slew, while driving and not cut by the range.
      if (cmd.fault == KNEECTL_FAULT_NONE && (cmd.status & KNEECTL_STATUS_RANGE_LIMITED) == 0u &&
          std::isfinite(p.safety.max_torque_rate_Nm_s)) {
        const float step = p.safety.max_torque_rate_Nm_s * dt_s * static_cast<float>(elapsed);
        ASSERT_LE(std::fabs(cmd.motor_torque_Nm - previous_torque_Nm), step * 1.0001f + 1e-5f) << "tick " << k;
      }
      // Nothing pushes outward at or past an end of the range (the true angle:
      // the only fresh one here).
      if (theta >= p.safety.theta_max_rad) {
        ASSERT_LE(cmd.motor_torque_Nm, 0.0f) << "tick " << k;
        ASSERT_EQ(cmd.current_mA, 0.0f) << "tick " << k;
      }
      if (theta <= p.safety.theta_min_rad) {
        ASSERT_GE(cmd.motor_torque_Nm, 0.0f) << "tick " << k;
      }

      if (s.has_sequence != 0u && (!source_known || s.sequence != last_fresh_sequence)) {
        last_fresh_sequence = s.sequence;
        last_fresh_theta = s.theta_rad;
        source_known = true;
      }
      ++sequence;
      previous_torque_Nm = cmd.motor_torque_Nm;
      motor_Nm = cmd.motor_torque_Nm;
      u = cmd.u_fes;
      ASSERT_TRUE(stepper.advance(plant, x, {motor_Nm, u}, dt_s * static_cast<float>(elapsed)));
    }
    // A controller that is not initialised answers with the safe command.
    kneectl_command none{};
    none.current_mA = 40.0f;
    kneectl_controller fresh{};
    EXPECT_EQ(kneectl_tick(&fresh, 0.5f, &none), KNEECTL_ERROR_NOT_INITIALIZED);
    EXPECT_TRUE(is_safe(none));
    EXPECT_EQ(none.fault, static_cast<std::uint32_t>(KNEECTL_FAULT_INVALID_CALL));
    EXPECT_EQ(kneectl_tick(nullptr, 0.5f, &none), KNEECTL_ERROR_NULL);
    EXPECT_TRUE(is_safe(none));
    ++n.error_returns;
  }
  std::printf("[ adversarial ] %llu ticks, %llu glitches, %llu error returns, %llu resets and %llu re-inits while faulted, "
              "%llu clears, %llu faulted ticks, every invariant checked on every tick\n",
              static_cast<unsigned long long>(n.ticks), static_cast<unsigned long long>(n.glitches),
              static_cast<unsigned long long>(n.error_returns), static_cast<unsigned long long>(n.resets_while_faulted),
              static_cast<unsigned long long>(n.reinits_while_faulted), static_cast<unsigned long long>(n.clears),
              static_cast<unsigned long long>(n.faulted_ticks));
  EXPECT_GT(n.glitches, 1000u);
  EXPECT_GT(n.resets_while_faulted, 50u);
  EXPECT_GT(n.reinits_while_faulted, 50u);
  EXPECT_GT(n.clears, 50u);
}

// The review's reproductions, one by one, through the C API.
TEST(CapiAdversarial, ResetAndReinitKeepAnEmergencyStopUntilAValidClear) {
  kneectl_params p;
  kneectl_default_params(&p);
  kneectl_controller ctrl{};
  ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);
  kneectl_command cmd{};
  ASSERT_EQ(kneectl_tick(&ctrl, 0.1f, &cmd), KNEECTL_OK);
  ASSERT_EQ(kneectl_emergency_stop(&ctrl), KNEECTL_OK);
  std::uint32_t cause = 0;
  ASSERT_EQ(kneectl_reset(&ctrl), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  kneectl_options o;
  kneectl_default_options(&o);
  ASSERT_EQ(kneectl_init_with_options(&ctrl, &p, &o), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  ASSERT_EQ(kneectl_init_estimator(&ctrl, &p), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  // A failed re-init, then a good one: still latched.
  kneectl_params bad = p;
  bad.rate_hz = 1e-5f;
  EXPECT_EQ(kneectl_init(&ctrl, &bad), KNEECTL_ERROR_INVALID_PARAMS);
  cmd.current_mA = 52.8f;
  EXPECT_EQ(kneectl_tick(&ctrl, 0.1f, &cmd), KNEECTL_ERROR_NOT_INITIALIZED);
  EXPECT_EQ(cmd.current_mA, 0.0f);
  EXPECT_EQ(cmd.fault, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);
  ASSERT_EQ(kneectl_tick(&ctrl, 0.1f, &cmd), KNEECTL_OK);
  EXPECT_TRUE(is_safe(cmd));
  EXPECT_EQ(cmd.fault, static_cast<std::uint32_t>(KNEECTL_FAULT_EMERGENCY_STOP));
  // Only a valid clear ends it.
  const kneectl_sample s{0.1f, 0u, 0u, 0u, 0u};
  ASSERT_EQ(kneectl_clear_fault(&ctrl, &s, nullptr), KNEECTL_OK);
  ASSERT_EQ(kneectl_tick(&ctrl, 0.1f, &cmd), KNEECTL_OK);
  EXPECT_EQ(cmd.fault, static_cast<std::uint32_t>(KNEECTL_FAULT_NONE));
  // The explicit power-on forgets it.
  ASSERT_EQ(kneectl_emergency_stop(&ctrl), KNEECTL_OK);
  ASSERT_EQ(kneectl_power_on_reset(&ctrl), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_NONE));
  // And on storage left not initialised by a failed re-init.
  ASSERT_EQ(kneectl_emergency_stop(&ctrl), KNEECTL_OK);
  EXPECT_EQ(kneectl_init(&ctrl, &bad), KNEECTL_ERROR_INVALID_PARAMS);
  ASSERT_EQ(kneectl_power_on_reset(&ctrl), KNEECTL_OK);
  ASSERT_EQ(kneectl_init(&ctrl, &p), KNEECTL_OK);
  kneectl_fault(&ctrl, &cause, nullptr);
  EXPECT_EQ(cause, static_cast<std::uint32_t>(KNEECTL_FAULT_NONE));
}

TEST(CapiAdversarial, UnsafeSettingsAreRefusedNamingTheCField) {
  const auto field_of = [](void (*mutate)(kneectl_params&)) {
    kneectl_params p;
    kneectl_default_params(&p);
    mutate(p);
    const char* field = "";
    const char* expected = "";
    if (kneectl_validate_params(&p, &field, &expected) == KNEECTL_OK) return std::string();
    return std::string(field);
  };
  EXPECT_EQ(field_of([](kneectl_params&) {}), "");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.fes_pid.output_min = 0.9f; }), "fes_pid.output_min");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.motor_pid.output_min = 35.0f; p.motor_pid.output_max = 35.0f; }),
            "motor_pid.output_min");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.motor_pid.output_min = -5.0f; p.motor_pid.output_max = -1.0f; }),
            "motor_pid.output_max");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_torque_Nm = 3.4e38f; }), "safety.max_torque_Nm");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_speed_rad_s = 3.4e38f; }), "safety.max_speed_rad_s");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.theta_max_rad = 3.4e38f; }), "safety.theta_max_rad");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.theta_margin_rad = 3.4e38f; }), "safety.theta_margin_rad");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_step_rad = 3.4e38f; }), "safety.max_step_rad");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_torque_rate_Nm_s = 3.4e38f; }),
            "safety.max_torque_rate_Nm_s");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_repeated_samples = 1000u; }), "safety.max_repeated_samples");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.max_missing_samples = 1000u; }), "safety.max_missing_samples");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.safety.fault_damping_Nm_s_rad = 200.0f; }),
            "safety.fault_damping_Nm_s_rad");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.rate_hz = 1e-5f; }), "rate_hz");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.rate_hz = 1.0f; }), "rate_hz");
  EXPECT_EQ(field_of([](kneectl_params& p) { p.reference.target_rad = 2.0f; }), "reference.target_rad");
  EXPECT_EQ(field_of([](kneectl_params& p) {
              p.reference.type = KNEECTL_REFERENCE_SINE;
              p.reference.offset_rad = 1.0f;
              p.reference.amplitude_rad = 1.0f;
              p.reference.frequency_hz = 0.2f;
            }),
            "reference.amplitude_rad");
}

}  // namespace
