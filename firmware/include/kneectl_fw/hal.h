/* The firmware's hardware boundary (docs/firmware.md). A board implements
 * these functions; the tick (firmware/src/rt_tick.cpp) and the fault
 * handlers (firmware/src/startup.cpp) are written against them only.
 * firmware/src/hal_mps2_sim.cpp implements them on QEMU mps2-an386, with the
 * simulated knee as the sensor and actuators and the board's CMSDK watchdog.
 *
 * Contract every implementation keeps:
 *  - kneectl_hal_init() leaves the outputs disabled (0 N·m, 0 mA).
 *  - Outputs are applied only while enabled; disabled, the actuators get 0
 *    whatever was written before or is written after.
 *  - kneectl_hal_disable_outputs() is the safe state: callable from any
 *    context (fault handlers, NMI), idempotent, never fails, needs no stack
 *    beyond its own frame and no initialised data besides the registers.
 *  - The write functions are only ever given commands that passed the safety
 *    supervisor (kneectl_tick_sample()); they may clamp further to the
 *    hardware's own limits but never add drive.
 *  - Nothing blocks; everything is bounded in time. */
#ifndef KNEECTL_FW_HAL_H
#define KNEECTL_FW_HAL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One sensor reading. */
typedef struct kneectl_hal_angle {
  float theta_rad;         /* knee angle, extension positive */
  uint32_t sequence;       /* the sensor's sample counter: advances by one per new sample */
  uint32_t emergency_stop; /* nonzero: the stop input is asserted */
} kneectl_hal_angle;

/* Fault sources for kneectl_hal_report_fault(). */
enum {
  KNEECTL_FW_FAULT_CONTROLLER = 1,     /* code: the latched KNEECTL_FAULT_* */
  KNEECTL_FW_FAULT_WATCHDOG = 2,       /* code: 0 */
  KNEECTL_FW_FAULT_HARDFAULT = 3,      /* code: SCB HFSR */
  KNEECTL_FW_FAULT_MEMMANAGE = 4,      /* code: SCB CFSR */
  KNEECTL_FW_FAULT_BUSFAULT = 5,       /* code: SCB CFSR */
  KNEECTL_FW_FAULT_USAGEFAULT = 6,     /* code: SCB CFSR */
  KNEECTL_FW_FAULT_NMI = 7,            /* an NMI that is not the watchdog */
  KNEECTL_FW_FAULT_UNEXPECTED_IRQ = 8, /* code: the exception number */
  KNEECTL_FW_FAULT_PARAMS = 9,         /* code: kneectl_blob_error or kneectl_error, see rt_main.cpp */
  KNEECTL_FW_FAULT_API = 10            /* code: the kneectl_error a tick returned */
};

/* Board set-up; outputs disabled. */
void kneectl_hal_init(void);

/* Reads the angle. Returns 0 on success; nonzero when the sensor reports an
 * error (the tick then feeds NaN to the controller, which latches a fault). */
int kneectl_hal_read_angle(kneectl_hal_angle* sample);

/* Motor torque command, N·m. */
void kneectl_hal_write_torque(float torque_Nm);

/* Stimulation command: the current in mA (eq 4, capped by the supervisor)
 * and the same command as a level u in [0, 1], for stimulators driven by a
 * normalised intensity or pulse width. */
void kneectl_hal_write_stimulation(float current_mA, float level);

/* The stimulator's state (issue 22): KNEECTL_STIM_FAULT_NONE (0) while it
 * works, else the KNEECTL_STIM_FAULT_* it reports (electrode error, link
 * lost, ...). Read before every tick; a nonzero value is passed to
 * kneectl_report_stimulator_fault(), so the motor takes over from that tick. */
uint32_t kneectl_hal_read_stimulator_status(void);

void kneectl_hal_enable_outputs(void);
void kneectl_hal_disable_outputs(void);

/* Starts the watchdog with a timeout of timeout_us (first expiry: the
 * watchdog interrupt, NMI on mps2; second: reset); 0 stops it (test builds,
 * at the end of a bounded run). */
void kneectl_hal_watchdog_start(uint32_t timeout_us);
void kneectl_hal_kick_watchdog(void);
/* Nonzero when the watchdog's interrupt is what is pending (for the NMI handler). */
int kneectl_hal_watchdog_fired(void);

/* Records a fault (source KNEECTL_FW_FAULT_*, code as listed there). Called
 * from the tick and from fault handlers, after the outputs are safe. */
void kneectl_hal_report_fault(uint32_t source, uint32_t code);

/* A free-running up-counter (DWT CYCCNT style) and its frequency, for the
 * deadline accounting. */
uint32_t kneectl_hal_cycles(void);
uint32_t kneectl_hal_cycles_hz(void);

#ifdef __cplusplus
}
#endif

#endif /* KNEECTL_FW_HAL_H */
