/* Host-only test helper (C++ behind a C interface) for capi_paper_test.c:
 * steps the C++ KneePlant<float> exactly as ClosedLoop<float> does, and runs
 * ClosedLoop<float> itself for the comparison. State is static: one user at a
 * time, tests only. */
#ifndef KNEECTL_TESTS_CAPI_PLANT_HELPER_H
#define KNEECTL_TESTS_CAPI_PLANT_HELPER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Ticks N of the paper scenario (ticks 0 … N are recorded). */
uint64_t capi_helper_duration_ticks(void);

/* Plant back to the scenario's initial state. */
void capi_helper_plant_reset(void);
float capi_helper_plant_theta_rad(void);
float capi_helper_plant_fatigue(void);
/* One tick (1/rate_hz) of RK4 with the commands held, as Rk4Stepper does. */
void capi_helper_plant_advance(float motor_torque_Nm, float u_fes);

/* One tick of the C++ ClosedLoop<float> run. */
typedef struct capi_helper_record {
  float theta_rad;
  float motor_torque_Nm;
  float u_fes;
  float fatigue_estimate;
  uint32_t mode;
  uint32_t status;
} capi_helper_record;

/* Runs ClosedLoop<float> over the paper scenario into out[0 … capacity).
 * Returns the ticks recorded, 0 if the run failed or did not fit. */
size_t capi_helper_reference_run(capi_helper_record* out, size_t capacity);

#ifdef __cplusplus
}
#endif

#endif
