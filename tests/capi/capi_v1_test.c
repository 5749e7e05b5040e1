/* C API v1 from C11 (issue 10 item 6): the API version, struct_size, the
 * layout as a C compiler sees it, every field of kneectl_params validated
 * with its C path named, faults from the sample (NaN, e-stop, stale
 * sequence, missed ticks) and from kneectl_emergency_stop(): safe outputs in
 * the same tick, latched, refused and accepted clears; reading and seeding
 * the fatigue estimate. Exit 0 on success, 1 on any failure. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_check.h"
#include "kneectl/kneectl.h"

/* The layout seen by C (kneectl_c.cpp asserts every offset on the C++ side). */
_Static_assert(sizeof(kneectl_params) == 184, "kneectl_params layout");
_Static_assert(offsetof(kneectl_params, struct_size) == 0, "struct_size first");
_Static_assert(offsetof(kneectl_params, scheduler) == 80, "kneectl_params.scheduler");
_Static_assert(offsetof(kneectl_params, safety) == 132, "kneectl_params.safety");
_Static_assert(sizeof(kneectl_safety_params) == 52, "kneectl_safety_params layout"); /* issue 19: + max_fault_damping_torque_Nm */
_Static_assert(sizeof(kneectl_sample) == 20, "kneectl_sample layout");
_Static_assert(sizeof(kneectl_command) == 56, "kneectl_command layout");
_Static_assert(offsetof(kneectl_command, fault) == 48, "kneectl_command.fault");
_Static_assert(sizeof(kneectl_controller) == KNEECTL_CONTROLLER_STORAGE_BYTES + 8, "kneectl_controller layout");

static void test_version_and_struct_size(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  const char* field = NULL;
  const char* expected = NULL;
  kneectl_params* short_params;

  CHECK(KNEECTL_API_VERSION == 4u); /* issue 24: kneectl_options gained the estimator options */
  CHECK(kneectl_api_version() == KNEECTL_API_VERSION);

  memset(&ctrl, 0, sizeof ctrl);
  kneectl_default_params(&params);
  CHECK(params.struct_size == sizeof(kneectl_params));
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_OK);

  params.struct_size = (uint32_t)sizeof(kneectl_params) - 4u; /* built against an older layout */
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_ERROR_STRUCT_SIZE);
  CHECK(field != NULL && strcmp(field, "struct_size") == 0);
  CHECK(expected != NULL && strlen(expected) > 0);
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_ERROR_STRUCT_SIZE);
  CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
  params.struct_size = 0u; /* never filled in */
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_ERROR_STRUCT_SIZE);

  /* A caller whose kneectl_params is only its struct_size: refused from that
   * field alone, nothing past it is read (the asan preset would report it). */
  short_params = malloc(sizeof(uint32_t));
  CHECK(short_params != NULL);
  if (short_params != NULL) {
    const uint32_t size = 4u;
    memcpy(short_params, &size, sizeof size);
    CHECK(kneectl_validate_params(short_params, &field, NULL) == KNEECTL_ERROR_STRUCT_SIZE);
    CHECK(kneectl_init(&ctrl, short_params) == KNEECTL_ERROR_STRUCT_SIZE);
    free(short_params);
  }
}

/* ---- every field of kneectl_params, with an invalid value ------------------- */
enum kind { F32, U32, U64 };
typedef struct field_case {
  const char* path; /* the C field path, from the member designator itself */
  size_t offset;
  size_t size;
  enum kind kind;
  double value;           /* converted to the field's type */
  int reference_type;     /* set reference.type first, or -1 */
  int valid;              /* 1: no invalid value exists; the value must be accepted */
} field_case;

#define FIELD(path) #path, offsetof(kneectl_params, path), sizeof(((kneectl_params*)0)->path)
#define BAD(path, kind, value) {FIELD(path), kind, value, -1, 0}
#define BAD_REF(path, kind, value, ref) {FIELD(path), kind, value, ref, 0}
#define GOOD(path, kind, value) {FIELD(path), kind, value, -1, 1}

static const field_case field_cases[] = {
    BAD(struct_size, U32, 4.0),
    BAD(rate_hz, F32, NAN),
    BAD(reference.type, U32, 3.0),
    BAD(reference.target_rad, F32, NAN),
    BAD(reference.ramp_s, F32, -1.0),
    BAD_REF(reference.slope_rad_s, F32, INFINITY, KNEECTL_REFERENCE_RAMP),
    BAD_REF(reference.offset_rad, F32, NAN, KNEECTL_REFERENCE_SINE),
    BAD_REF(reference.amplitude_rad, F32, -INFINITY, KNEECTL_REFERENCE_SINE),
    BAD_REF(reference.frequency_hz, F32, -1.0, KNEECTL_REFERENCE_SINE),
    BAD(motor_pid.kp, F32, NAN),
    BAD(motor_pid.ki, F32, INFINITY),
    BAD(motor_pid.kd, F32, NAN),
    BAD(motor_pid.output_min, F32, NAN),
    BAD(motor_pid.output_max, F32, NAN),
    BAD(fes_pid.kp, F32, NAN),
    BAD(fes_pid.ki, F32, NAN),
    BAD(fes_pid.kd, F32, -INFINITY),
    BAD(fes_pid.output_min, F32, -0.5),
    BAD(fes_pid.output_max, F32, 2.0),
    BAD(transfer, U32, 2.0),
    BAD(scheduler.type, U32, 4.0),
    BAD(scheduler.fatigue_threshold, F32, 1.5),
    BAD(scheduler.dwell_ticks, U64, -1.0), /* UINT64_MAX: dwell + period overflows */
    BAD(scheduler.period_ticks, U64, 0.0),
    BAD(observer.activation_tau_s, F32, 0.0),
    BAD(observer.fatigue_tau_s, F32, -1.0),
    BAD(observer.recovery_tau_s, F32, INFINITY),
    BAD(observer.mu_min, F32, 1.0),
    BAD(observer.substeps, U32, 0.0),
    BAD(stimulator.threshold_current_mA, F32, -1.0),
    BAD(stimulator.saturation_current_mA, F32, 10.0), /* below the threshold */
    BAD(safety.max_current_mA, F32, 131.0),
    BAD(safety.max_current_mA, F32, 10.0), /* below the stimulator's threshold (cross-check) */
    BAD(safety.max_torque_Nm, F32, 0.0),
    BAD(safety.max_torque_rate_Nm_s, F32, 0.0),
    GOOD(safety.max_torque_rate_Nm_s, F32, INFINITY), /* off */
    BAD(safety.theta_min_rad, F32, NAN),
    BAD(safety.theta_max_rad, F32, -1.0), /* below theta_min */
    BAD(safety.theta_margin_rad, F32, -0.1),
    BAD(safety.max_speed_rad_s, F32, 0.0),
    BAD(safety.max_step_rad, F32, -1.0),
    GOOD(safety.max_repeated_samples, U32, 100.0), /* at most 100 since issue 20: a frozen sensor must fault */
    BAD(safety.max_repeated_samples, U32, 4294967295.0),
    GOOD(safety.max_missing_samples, U32, 100.0),
    BAD(safety.max_missing_samples, U32, 101.0),
    BAD(safety.max_torque_Nm, F32, 3.0e38),        /* issue 20: physical upper bounds */
    BAD(safety.max_speed_rad_s, F32, 3.0e38),
    BAD(safety.theta_max_rad, F32, 3.0e38),
    BAD(safety.theta_margin_rad, F32, 3.0e38),
    BAD(safety.max_step_rad, F32, 3.0e38),
    BAD(safety.max_torque_rate_Nm_s, F32, 3.0e38),
    BAD(safety.fault_damping_Nm_s_rad, F32, 200.0), /* above 0.343 J rate_hz */
    GOOD(safety.fault_damping_Nm_s_rad, F32, 26.0),
    BAD(rate_hz, F32, 1.0),                         /* below 20 Hz */
    BAD(motor_pid.output_min, F32, 35.0),           /* the limits must contain 0 */
    BAD(safety.max_missed_ticks, U32, 101.0),
    BAD(safety.fault_damping_Nm_s_rad, F32, -1.0),
    BAD(safety.max_fault_damping_torque_Nm, F32, -1.0),   /* issue 19 */
    BAD(safety.max_fault_damping_torque_Nm, F32, 201.0),
    GOOD(safety.max_fault_damping_torque_Nm, F32, 5.0),
};

static void set_field(kneectl_params* p, const field_case* c) {
  unsigned char* base = (unsigned char*)p + c->offset;
  if (c->kind == F32) {
    const float v = (float)c->value;
    memcpy(base, &v, sizeof v);
  } else if (c->kind == U32) {
    const uint32_t v = (uint32_t)c->value;
    memcpy(base, &v, sizeof v);
  } else {
    const uint64_t v = c->value < 0.0 ? UINT64_MAX : (uint64_t)c->value;
    memcpy(base, &v, sizeof v);
  }
}

static void test_every_field_named(void) {
  const size_t n = sizeof field_cases / sizeof field_cases[0];
  const size_t fields_end = offsetof(kneectl_params, safety) + sizeof(kneectl_safety_params);
  unsigned char covered[sizeof(kneectl_params)];
  size_t i;

  memset(covered, 0, sizeof covered);
  for (i = 0; i < n; ++i) {
    const field_case* c = &field_cases[i];
    kneectl_params params;
    kneectl_controller ctrl;
    memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
    const char* field = "unset";
    const char* expected = NULL;
    kneectl_error rc;

    CHECK(c->size == (c->kind == U64 ? 8u : 4u));
    memset(covered + c->offset, 1, c->size);
    kneectl_default_params(&params);
    if (c->reference_type >= 0) params.reference.type = (uint32_t)c->reference_type;
    CHECK(kneectl_validate_params(&params, NULL, NULL) == KNEECTL_OK);
    set_field(&params, c);
    rc = kneectl_validate_params(&params, &field, &expected);
    if (c->valid) {
      if (rc != KNEECTL_OK) fprintf(stderr, "%s: refused (%s), expected accepted\n", c->path, field);
      CHECK(rc == KNEECTL_OK);
      CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
      continue;
    }
    CHECK(rc == (strcmp(c->path, "struct_size") == 0 ? KNEECTL_ERROR_STRUCT_SIZE : KNEECTL_ERROR_INVALID_PARAMS));
    if (rc == KNEECTL_OK || strcmp(field, c->path) != 0) {
      fprintf(stderr, "%s = %g: reported field \"%s\"\n", c->path, c->value, rc == KNEECTL_OK ? "(accepted)" : field);
      ++failures;
    }
    CHECK(expected != NULL && strlen(expected) > 0);
    CHECK(kneectl_init(&ctrl, &params) == rc);
  }
  /* The table lists every field: the structs have no interior padding, so
   * every byte up to the last field belongs to a field set above. */
  for (i = 0; i < fields_end; ++i) {
    if (!covered[i]) {
      fprintf(stderr, "kneectl_params byte %zu: no field case\n", i);
      ++failures;
      break;
    }
  }
  printf("validation: %zu field cases, every C field of kneectl_params named by its path\n", n);
}

/* ---- faults ------------------------------------------------------------------------ */
static kneectl_sample sample_at(float theta_rad, uint32_t sequence) {
  kneectl_sample s;
  memset(&s, 0, sizeof s);
  s.theta_rad = theta_rad;
  s.sequence = sequence;
  s.has_sequence = 1u;
  return s;
}

static int is_safe(const kneectl_command* cmd, uint32_t cause) {
  return cmd->motor_torque_Nm == 0.0f && cmd->u_fes == 0.0f && cmd->current_mA == 0.0f && cmd->fault == cause &&
         (cmd->status & KNEECTL_STATUS_FAULT) != 0u;
}

/* A controller driving FES (u > 0: the reference ramps away from θ) for a few
 * ticks with fresh samples; returns the next sequence number. */
static uint32_t start_driving(kneectl_controller* ctrl, kneectl_params* params) {
  uint32_t seq;
  kneectl_command cmd;
  kneectl_default_params(params);
  CHECK(kneectl_init(ctrl, params) == KNEECTL_OK);
  for (seq = 0; seq < 20u; ++seq) {
    kneectl_sample s = sample_at(0.0f, seq);
    CHECK(kneectl_tick_sample(ctrl, &s, &cmd) == KNEECTL_OK);
  }
  CHECK(cmd.fault == KNEECTL_FAULT_NONE && (cmd.status & KNEECTL_STATUS_FAULT) == 0u);
  CHECK(cmd.mode == KNEECTL_MODE_FES && cmd.u_fes > 0.0f && cmd.current_mA > 0.0f);
  return seq;
}

/* The fault found in `bad` gives the safe state in the same tick, stays
 * latched on good samples, is not cleared by `bad_clear`, and is cleared by a
 * valid sample. */
static void check_fault(const char* name, kneectl_sample bad, uint32_t cause, kneectl_sample bad_clear,
                        uint32_t clear_blocker) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  uint32_t seq = start_driving(&ctrl, &params);
  uint32_t got_cause = 99u;
  uint64_t fault_tick = 0;
  uint32_t blocking = 99u;
  uint64_t tick;
  int k;
  kneectl_sample good;

  CHECK(kneectl_fault(&ctrl, &got_cause, &fault_tick) == KNEECTL_OK);
  CHECK(got_cause == KNEECTL_FAULT_NONE && fault_tick == 0u);
  CHECK(kneectl_tick_sample(&ctrl, &bad, &cmd) == KNEECTL_OK);
  if (!is_safe(&cmd, cause)) fprintf(stderr, "%s: fault %u, u %g\n", name, (unsigned)cmd.fault, (double)cmd.u_fes);
  CHECK(is_safe(&cmd, cause));
  tick = cmd.tick;
  CHECK(kneectl_fault(&ctrl, &got_cause, &fault_tick) == KNEECTL_OK);
  CHECK(got_cause == cause && fault_tick == tick);

  seq = bad.sequence + 1u;
  for (k = 0; k < 3; ++k) { /* latched: good samples do not leave the fault */
    good = sample_at(0.0f, seq++);
    CHECK(kneectl_tick_sample(&ctrl, &good, &cmd) == KNEECTL_OK);
    CHECK(is_safe(&cmd, cause));
  }
  CHECK(kneectl_clear_fault(&ctrl, &bad_clear, &blocking) == KNEECTL_ERROR_CLEAR_REFUSED);
  CHECK(blocking == clear_blocker);
  CHECK(kneectl_fault(&ctrl, &got_cause, NULL) == KNEECTL_OK && got_cause == cause);

  good = sample_at(0.0f, seq++);
  CHECK(kneectl_clear_fault(&ctrl, &good, &blocking) == KNEECTL_OK);
  CHECK(blocking == KNEECTL_FAULT_NONE);
  CHECK(kneectl_fault(&ctrl, &got_cause, &fault_tick) == KNEECTL_OK);
  CHECK(got_cause == KNEECTL_FAULT_NONE && fault_tick == 0u);
  for (k = 0; k < 5; ++k) {
    good = sample_at(0.0f, seq++);
    CHECK(kneectl_tick_sample(&ctrl, &good, &cmd) == KNEECTL_OK);
    CHECK(cmd.fault == KNEECTL_FAULT_NONE && (cmd.status & KNEECTL_STATUS_FAULT) == 0u);
  }
  CHECK(cmd.u_fes > 0.0f); /* driving again */
  CHECK(kneectl_clear_fault(&ctrl, &good, NULL) == KNEECTL_OK); /* nothing latched: OK */
}

static void test_faults(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  kneectl_sample s;
  kneectl_sample nan_sample = sample_at(NAN, 20u);
  kneectl_sample stop = sample_at(0.0f, 20u);
  kneectl_sample missed = sample_at(0.0f, 20u);
  kneectl_sample outside = sample_at(2.0f, 20u); /* 115°: past theta_max + margin */
  uint32_t seq;
  uint32_t cause = 99u;
  int k;

  stop.emergency_stop = 1u;
  missed.missed_ticks = 6u; /* default max_missed_ticks 5 */
  check_fault("NaN", nan_sample, KNEECTL_FAULT_MEASUREMENT_NOT_FINITE, nan_sample,
              KNEECTL_FAULT_MEASUREMENT_NOT_FINITE);
  check_fault("e-stop input", stop, KNEECTL_FAULT_EMERGENCY_STOP, stop, KNEECTL_FAULT_EMERGENCY_STOP);
  check_fault("missed ticks", missed, KNEECTL_FAULT_TICKS_MISSED, outside, KNEECTL_FAULT_THETA_OUT_OF_RANGE);
  /* 0 → 115° in one tick: the step is the first cause found, before the range. */
  check_fault("jump out of range", outside, KNEECTL_FAULT_MEASUREMENT_JUMP, outside, KNEECTL_FAULT_THETA_OUT_OF_RANGE);

  /* Stale sequence: repeats are flagged, and the sixth repeat (default
   * max_repeated_samples 5) is a fault in that tick. */
  seq = start_driving(&ctrl, &params);
  s = sample_at(0.0f, seq - 1u);
  for (k = 1; k <= 5; ++k) {
    CHECK(kneectl_tick_sample(&ctrl, &s, &cmd) == KNEECTL_OK);
    CHECK((cmd.status & KNEECTL_STATUS_SAMPLE_REPEATED) != 0u && cmd.fault == KNEECTL_FAULT_NONE);
    CHECK(cmd.u_fes > 0.0f);
  }
  CHECK(kneectl_tick_sample(&ctrl, &s, &cmd) == KNEECTL_OK);
  CHECK(is_safe(&cmd, KNEECTL_FAULT_SAMPLE_REPEATED));
  s = sample_at(0.0f, seq);
  CHECK(kneectl_clear_fault(&ctrl, &s, NULL) == KNEECTL_OK);
  CHECK(kneectl_tick_sample(&ctrl, &s, &cmd) == KNEECTL_OK);
  CHECK(cmd.fault == KNEECTL_FAULT_NONE); /* the clearing sample is the history's start, not a repeat fault */

  /* Missed ticks under the limit: flagged, time moves on, no fault. */
  s = sample_at(0.0f, seq + 4u);
  s.missed_ticks = 3u;
  {
    const uint64_t before = cmd.tick;
    CHECK(kneectl_tick_sample(&ctrl, &s, &cmd) == KNEECTL_OK);
    CHECK(cmd.tick == before + 4u && (cmd.status & KNEECTL_STATUS_TICKS_MISSED) != 0u);
    CHECK(cmd.fault == KNEECTL_FAULT_NONE);
  }

  /* kneectl_emergency_stop(): the next tick is safe; the first cause is kept. */
  seq = start_driving(&ctrl, &params);
  CHECK(kneectl_emergency_stop(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_fault(&ctrl, &cause, NULL) == KNEECTL_OK && cause == KNEECTL_FAULT_EMERGENCY_STOP);
  CHECK(kneectl_tick(&ctrl, NAN, &cmd) == KNEECTL_OK);
  CHECK(is_safe(&cmd, KNEECTL_FAULT_EMERGENCY_STOP)); /* not measurement_not_finite */
  s = sample_at(0.0f, seq);
  CHECK(kneectl_clear_fault(&ctrl, &s, &cause) == KNEECTL_OK && cause == KNEECTL_FAULT_NONE);

  /* kneectl_reset() keeps a latched fault (issue 20; it used to clear it);
   * only the explicit power-on reset forgets it. */
  CHECK(kneectl_emergency_stop(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_reset(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_fault(&ctrl, &cause, NULL) == KNEECTL_OK && cause == KNEECTL_FAULT_EMERGENCY_STOP);
  CHECK(kneectl_power_on_reset(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_fault(&ctrl, &cause, NULL) == KNEECTL_OK && cause == KNEECTL_FAULT_NONE);

  /* The safety params reach the controller: a current cap just above the threshold binds. */
  kneectl_default_params(&params);
  params.safety.max_current_mA = 19.0f; /* threshold 18.1 mA */
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
  for (k = 0; k < 300; ++k) CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_OK);
  CHECK(cmd.current_mA <= 19.0f && cmd.current_mA > 18.0f);
  CHECK((cmd.status & KNEECTL_STATUS_CURRENT_LIMITED) != 0u);

  /* Argument checks. */
  CHECK(kneectl_tick_sample(&ctrl, NULL, &cmd) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_tick_sample(&ctrl, &s, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_clear_fault(&ctrl, NULL, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_fault(NULL, &cause, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_emergency_stop(NULL) == KNEECTL_ERROR_NULL);
  memset(&ctrl, 0, sizeof ctrl);
  CHECK(kneectl_tick_sample(&ctrl, &s, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
  CHECK(kneectl_fault(&ctrl, &cause, NULL) == KNEECTL_ERROR_NOT_INITIALIZED);
  CHECK(kneectl_emergency_stop(&ctrl) == KNEECTL_ERROR_NOT_INITIALIZED);
  CHECK(kneectl_clear_fault(&ctrl, &s, NULL) == KNEECTL_ERROR_NOT_INITIALIZED);
}

/* ---- fatigue estimate ---------------------------------------------------------------- */
static void test_fatigue_seed(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  float mu = -1.0f;
  float saved;
  float after;
  int k;

  kneectl_default_params(&params);
  params.scheduler.type = KNEECTL_SCHEDULER_FES_ONLY;
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_OK && mu == 1.0f);
  for (k = 0; k < 1000; ++k) CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_OK); /* 10 s of stimulation */
  CHECK(kneectl_fatigue_estimate(&ctrl, &saved) == KNEECTL_OK);
  CHECK(saved < 1.0f && saved >= 0.5f);

  /* A session resumed after a reset: seeded, the next tick starts from it. */
  CHECK(kneectl_reset(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_OK && mu == 1.0f);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, saved, 0.5f) == KNEECTL_OK);
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_OK);
  CHECK(mu == saved); /* exact for μ in [0.5, 1]: it is stored as 1 − μ */
  CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_OK);
  CHECK(cmd.fatigue_estimate == saved);

  /* Out of range: refused, nothing changed. */
  CHECK(kneectl_fatigue_estimate(&ctrl, &after) == KNEECTL_OK);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 1.5f, 0.0f) == KNEECTL_ERROR_OUT_OF_RANGE);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 0.0f, 0.0f) == KNEECTL_ERROR_OUT_OF_RANGE); /* below mu_min */
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, NAN, 0.0f) == KNEECTL_ERROR_OUT_OF_RANGE);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 0.9f, -0.1f) == KNEECTL_ERROR_OUT_OF_RANGE);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 0.9f, 1.5f) == KNEECTL_ERROR_OUT_OF_RANGE);
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_OK && mu == after);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, params.observer.mu_min, 1.0f) == KNEECTL_OK); /* both ends */
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 1.0f, 0.0f) == KNEECTL_OK);

  CHECK(kneectl_fatigue_estimate(&ctrl, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_seed_fatigue_estimate(NULL, 1.0f, 0.0f) == KNEECTL_ERROR_NULL);
  memset(&ctrl, 0, sizeof ctrl);
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_ERROR_NOT_INITIALIZED);
  CHECK(kneectl_seed_fatigue_estimate(&ctrl, 1.0f, 0.0f) == KNEECTL_ERROR_NOT_INITIALIZED);
}

/* Issue 15: the observer has no uncertainty estimate (NAN); the estimator's
 * σ of μ̂ is finite and grows from 0 as the muscle is stimulated. */
static void test_fatigue_std(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  float sd = 0.0f;
  float mu = -1.0f;
  int k;

  kneectl_default_params(&params);
  params.scheduler.type = KNEECTL_SCHEDULER_FES_ONLY;
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
  CHECK(kneectl_fatigue_std(&ctrl, &sd) == KNEECTL_OK && isnan(sd));
  CHECK(kneectl_init_estimator(&ctrl, &params) == KNEECTL_OK);
  CHECK(kneectl_fatigue_std(&ctrl, &sd) == KNEECTL_OK && sd == 0.0f); /* a rested muscle: μ = 1 is known */
  for (k = 0; k < 1000; ++k) CHECK(kneectl_tick(&ctrl, 0.01f * (float)k / 1000.0f, &cmd) == KNEECTL_OK);
  CHECK(cmd.fault == KNEECTL_FAULT_NONE);
  CHECK(kneectl_fatigue_std(&ctrl, &sd) == KNEECTL_OK && sd > 0.0f && sd < 1.0f);
  /* A knee that barely moves under full stimulation reads as a muscle with
   * next to no torque (s at its floor, μ̂ towards μ_min): in range, not NaN. */
  CHECK(kneectl_fatigue_estimate(&ctrl, &mu) == KNEECTL_OK && mu >= 0.0f && mu <= 1.0f);
  CHECK(kneectl_fatigue_std(&ctrl, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_init_estimator(NULL, &params) == KNEECTL_ERROR_NULL);
  params.rate_hz = -1.0f;
  CHECK(kneectl_init_estimator(&ctrl, &params) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(kneectl_fatigue_std(&ctrl, &sd) == KNEECTL_ERROR_NOT_INITIALIZED);
}

int main(void) {
  test_version_and_struct_size();
  test_every_field_named();
  test_faults();
  test_fatigue_seed();
  test_fatigue_std();
  return checks_passed("capi_v1_test");
}
