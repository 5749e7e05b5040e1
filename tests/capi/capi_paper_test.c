/* The C API from C11: the paper scenario with kneectl_tick() driving the
 * plant (stepped by the C++ test helper), against the C++ ClosedLoop<float>
 * run of the same scenario. Both execute the same float operations on the
 * same host, so the assertion is exact: every tick's θ, motor torque, u and
 * μ̂ bit-identical (memcmp), the same mode and status, and no fault (the
 * default safety limits never bind in the paper run). Also: the API's
 * error paths (NULL, invalid params with the field named, tick before init).
 * Exit 0 on success, 1 on any failure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capi_plant_helper.h"
#include "c_check.h"
#include "kneectl/kneectl.h"

static int same_bits(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }

static void test_error_paths(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  const char* field = NULL;
  const char* expected = NULL;

  kneectl_default_params(&params);
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_OK);
  CHECK(kneectl_init(NULL, &params) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_init(&ctrl, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
  CHECK(kneectl_reset(&ctrl) == KNEECTL_ERROR_NOT_INITIALIZED);

  params.rate_hz = -1.0f;
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(field != NULL && strcmp(field, "rate_hz") == 0);
  CHECK(expected != NULL && strlen(expected) > 0);
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);

  kneectl_default_params(&params);
  params.scheduler.type = 7u;
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(strcmp(field, "scheduler.type") == 0);

  kneectl_default_params(&params);
  params.fes_pid.output_max = 2.0f;
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(kneectl_validate_params(&params, &field, &expected) == KNEECTL_ERROR_INVALID_PARAMS);
  CHECK(strcmp(field, "fes_pid.output_max") == 0);

  kneectl_default_params(&params);
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
  CHECK(kneectl_tick(&ctrl, 0.0f, NULL) == KNEECTL_ERROR_NULL);
  CHECK(kneectl_tick(&ctrl, NAN, &cmd) == KNEECTL_OK);
  CHECK((cmd.status & KNEECTL_STATUS_MEASUREMENT_NOT_FINITE) != 0u);
  CHECK(cmd.motor_torque_Nm == 0.0f && cmd.u_fes == 0.0f);
  CHECK(cmd.fault == KNEECTL_FAULT_MEASUREMENT_NOT_FINITE);
  CHECK(kneectl_reset(&ctrl) == KNEECTL_OK);
  CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_OK);
  CHECK(cmd.tick == 0u);
}

static void test_paper_scenario(void) {
  const size_t capacity = (size_t)capi_helper_duration_ticks() + 1u;
  capi_helper_record* reference = malloc(capacity * sizeof *reference); /* host test, not the controller */
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  size_t n;
  size_t k;
  size_t mismatches = 0;
  size_t mode_switches = 0;
  uint32_t previous_mode = 0;

  CHECK(reference != NULL);
  if (reference == NULL) return;
  n = capi_helper_reference_run(reference, capacity);
  CHECK(n == capacity);
  if (n != capacity) {
    free(reference);
    return;
  }

  kneectl_default_params(&params);
  CHECK(kneectl_init(&ctrl, &params) == KNEECTL_OK);
  capi_helper_plant_reset();
  for (k = 0; k < n; ++k) {
    kneectl_command cmd;
    const float theta = capi_helper_plant_theta_rad();
    const capi_helper_record* r = &reference[k];
    if (kneectl_tick(&ctrl, theta, &cmd) != KNEECTL_OK) {
      CHECK(0);
      break;
    }
    if (cmd.tick != k || !same_bits(theta, r->theta_rad) || !same_bits(cmd.motor_torque_Nm, r->motor_torque_Nm) ||
        !same_bits(cmd.u_fes, r->u_fes) || !same_bits(cmd.fatigue_estimate, r->fatigue_estimate) ||
        cmd.mode != r->mode || cmd.status != r->status || cmd.fault != KNEECTL_FAULT_NONE) {
      if (mismatches < 5)
        fprintf(stderr, "tick %zu: C API theta %.9g mode %u torque %.9g u %.9g | C++ theta %.9g mode %u torque %.9g u %.9g\n",
                k, (double)theta, (unsigned)cmd.mode, (double)cmd.motor_torque_Nm, (double)cmd.u_fes,
                (double)r->theta_rad, (unsigned)r->mode, (double)r->motor_torque_Nm, (double)r->u_fes);
      ++mismatches;
    }
    if (k > 0 && cmd.mode != previous_mode) ++mode_switches;
    previous_mode = cmd.mode;
    capi_helper_plant_advance(cmd.motor_torque_Nm, cmd.u_fes);
  }
  CHECK(mismatches == 0);
  /* Not a copy of the expected figures: only that the run exercised the
   * scheduler at all, so a comparison of two idle runs cannot pass. */
  CHECK(mode_switches > 0);
  printf("C API vs C++ ClosedLoop<float>: %zu ticks, %zu mismatching, %zu mode switches, final fatigue %.7f\n", n,
         mismatches, mode_switches, (double)capi_helper_plant_fatigue());
  free(reference);
}

int main(void) {
  test_error_paths();
  test_paper_scenario();
  return checks_passed("capi_paper_test");
}
