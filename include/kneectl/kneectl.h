/* kneectl C API (v3; the v1 functions unchanged): the hybrid knee controller (spec §4, §5) with its safety
 * supervisor (docs/safety.md) for C callers and firmware, Scalar = float.
 * C11 and C++ compatible; plain structs only.
 *
 * Real-time use: kneectl_init() validates and constructs (call it at start-up
 * or when reconfiguring); kneectl_tick() / kneectl_tick_sample() are bounded
 * in time, never allocate, never block and do no I/O. The controller lives in
 * caller-owned storage (kneectl_controller), so it can be a static, a stack
 * object or sit in a dedicated RAM section; nothing uses the heap. Not
 * thread-safe per controller: one caller ticks one controller.
 *
 * Safety: every tick passes the supervisor (kneectl_safety_params). A fault
 * (e-stop, bad or stale sample, missed ticks, range, speed) commands 0 mA and
 * 0 N·m in the tick it is found and latches with its first cause
 * (kneectl_command.fault, kneectl_fault()) until kneectl_clear_fault()
 * accepts a valid sample.
 *
 * Versioning: KNEECTL_API_VERSION is the header's version; kneectl_api_version()
 * the library's (compare them at start-up). kneectl_params starts with
 * struct_size (set by kneectl_default_params()); a params whose struct_size
 * is not this library's sizeof(kneectl_params) is refused. Layout rule: fields
 * are only appended; any change to a struct's layout or meaning bumps
 * KNEECTL_API_VERSION (kneectl_c.cpp asserts every size; the ctest
 * capi_abi_layout holds every offset to tests/data/capi_abi_layout.txt).
 *
 * Validation errors name the C field path, e.g. "scheduler.period_ticks",
 * "safety.max_current_mA".
 *
 * Units are in the field names: _rad, _s, _hz, _mA, _Nm; gains act on errors
 * in radians. */
#ifndef KNEECTL_KNEECTL_H
#define KNEECTL_KNEECTL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* This header's API version; kneectl_api_version() returns the library's. */
#define KNEECTL_API_VERSION 4u
/* 2: issue 22, the storage grew (stimulation config and limits).
 * 3: issue 19, the storage is 4096 B (KNEECTL_CONTROLLER_STORAGE_BYTES), and
 *    kneectl_safety_params gained max_fault_damping_torque_Nm at its end
 *    (48 -> 52 B; it sits in what was kneectl_params' tail padding, so
 *    sizeof(kneectl_params) stays 184). No function changed. A v1/v2 caller
 *    recompiles (its kneectl_controller objects grow) and starts its params
 *    from kneectl_default_params(), never from raw bytes, so the new field is
 *    0 (off). Source stays compatible; the library's SONAME moved to 0.2.
 * 4: issue 24, kneectl_options gained kneectl_estimator_options estimator at
 *    its end (the estimator's tuning; 140 -> 172 B), and the parameter block
 *    (params_blob.h) carries kneectl_options too: its read and write take
 *    one. kneectl_params is unchanged. A v3 binary's options (struct_size
 *    140) are refused with KNEECTL_ERROR_STRUCT_SIZE, never half read; source
 *    that fills its options from kneectl_default_options() recompiles as is. */

/* Return codes. */
typedef enum kneectl_error {
  KNEECTL_OK = 0,
  KNEECTL_ERROR_NULL = 1,            /* a required pointer was NULL */
  KNEECTL_ERROR_INVALID_PARAMS = 2,  /* params failed validation; see kneectl_validate_params() */
  KNEECTL_ERROR_NOT_INITIALIZED = 3, /* called before a successful kneectl_init() */
  KNEECTL_ERROR_STRUCT_SIZE = 4,     /* params.struct_size is not this library's sizeof(kneectl_params) */
  KNEECTL_ERROR_CLEAR_REFUSED = 5,   /* kneectl_clear_fault(): the sample is not valid; fault kept */
  KNEECTL_ERROR_OUT_OF_RANGE = 6     /* kneectl_seed_fatigue_estimate(): a value out of range */
} kneectl_error;

/* Reference types (spec §4). */
enum {
  KNEECTL_REFERENCE_RAMP_HOLD = 0, /* 0 → target over ramp_s, then held */
  KNEECTL_REFERENCE_RAMP = 1,      /* slope · t, capped at target */
  KNEECTL_REFERENCE_SINE = 2       /* offset + amplitude · sin(2π f t) */
};

/* Scheduler types (spec §5). HYSTERESIS: FES until μ̂ < fatigue_threshold,
 * the motor until μ̂ >= kneectl_options.recovery_threshold (0.98 with
 * kneectl_init(), which then needs fatigue_threshold < 0.98). */
enum {
  KNEECTL_SCHEDULER_PDT = 0,
  KNEECTL_SCHEDULER_FES_ONLY = 1,
  KNEECTL_SCHEDULER_ROBOT_ONLY = 2,
  KNEECTL_SCHEDULER_HYSTERESIS = 3
};

/* What the incoming loop's integrator does at a mode change (spec §4 step 4). */
enum { KNEECTL_TRANSFER_HOLD = 0, KNEECTL_TRANSFER_RESET = 1 };

/* Modes: the paper's switch signal δ. */
enum { KNEECTL_MODE_MOTOR = 1, KNEECTL_MODE_FES = 2 };

/* Why the outputs are off: kneectl_command.fault, kneectl_fault(), the
 * blocking cause of kneectl_clear_fault(). Stable codes (docs/safety.md). */
enum {
  KNEECTL_FAULT_NONE = 0,
  KNEECTL_FAULT_EMERGENCY_STOP = 1,         /* the stop input or kneectl_emergency_stop() */
  KNEECTL_FAULT_MEASUREMENT_NOT_FINITE = 2, /* θ was NaN or ±inf */
  KNEECTL_FAULT_MEASUREMENT_JUMP = 3,       /* θ moved more than max_step_rad per tick */
  KNEECTL_FAULT_SAMPLE_REPEATED = 4,        /* sequence repeated more than max_repeated_samples ticks */
  KNEECTL_FAULT_SAMPLES_MISSING = 5,        /* sequence skipped more than max_missing_samples */
  KNEECTL_FAULT_TICKS_MISSED = 6,           /* more than max_missed_ticks reported missed */
  KNEECTL_FAULT_THETA_OUT_OF_RANGE = 7,     /* θ beyond [theta_min, theta_max] by more than the margin */
  KNEECTL_FAULT_SPEED_LIMIT = 8,            /* |θ̇| above max_speed_rad_s */
  KNEECTL_FAULT_OUTPUT_NOT_FINITE = 9,      /* a PID produced NaN or ±inf */
  KNEECTL_FAULT_ESTIMATE_NOT_FINITE = 10,   /* the fatigue model went NaN or ±inf */
  KNEECTL_FAULT_SAMPLE_INCONSISTENT = 11,   /* a repeated sequence with a changed θ, a sequence that
                                               vanished, or more missed ticks than the sequence advanced */
  KNEECTL_FAULT_INVALID_CALL = 12,          /* a call failed (NULL sample, not initialised): the command
                                               it wrote is the safe state */
  KNEECTL_FAULT_STIMULATOR = 13            /* the stimulator failed, with on_stimulator_fault all_off */
};

/* Bits of kneectl_command.status: all of include/kneectl/status.hpp (src/capi/kneectl_c.cpp asserts each). */
#define KNEECTL_STATUS_MEASUREMENT_NOT_FINITE (1u << 0) /* θ was NaN/inf (a fault) */
#define KNEECTL_STATUS_OUTPUT_NOT_FINITE (1u << 1)      /* PID output NaN/inf (a fault) */
#define KNEECTL_STATUS_FES_SATURATED (1u << 2)          /* FES PID asked for u outside its limits */
#define KNEECTL_STATUS_MODE_CHANGED (1u << 3)           /* this tick switched actuator */
#define KNEECTL_STATUS_FAULT (1u << 4)                  /* latched fault: outputs in the safe state */
#define KNEECTL_STATUS_CURRENT_LIMITED (1u << 5)        /* stimulation cut to safety.max_current_mA */
#define KNEECTL_STATUS_TORQUE_LIMITED (1u << 6)         /* motor torque cut to ±safety.max_torque_Nm */
#define KNEECTL_STATUS_TORQUE_RATE_LIMITED (1u << 7)    /* motor torque slew-limited */
#define KNEECTL_STATUS_RANGE_LIMITED (1u << 8)          /* a command driving past the range was cut */
#define KNEECTL_STATUS_SAMPLE_REPEATED (1u << 9)        /* the sample sequence did not advance */
#define KNEECTL_STATUS_TICKS_MISSED (1u << 10)          /* the caller reported missed ticks */
#define KNEECTL_STATUS_HANDOVER (1u << 11)              /* a blend drives both actuators */
#define KNEECTL_STATUS_DEGRADED (1u << 12)              /* the stimulator failed: the motor holds the knee alone */
#define KNEECTL_STATUS_PULSE_LIMITED (1u << 13)         /* current cut to the charge / density / protocol limit */
#define KNEECTL_STATUS_CURRENT_RATE_LIMITED (1u << 14)  /* current rise slew-limited */

/* Stimulator faults for kneectl_report_stimulator_fault() (docs/stimulator.md). */
enum {
  KNEECTL_STIM_FAULT_NONE = 0,
  KNEECTL_STIM_FAULT_ELECTRODE_ERROR = 1, /* electrode off, or a timeout / low-current channel state */
  KNEECTL_STIM_FAULT_LINK_LOST = 2,       /* no ack within the bounded wait */
  KNEECTL_STIM_FAULT_BAD_REPLY = 3,       /* a malformed, checksum-failing or out-of-order reply */
  KNEECTL_STIM_FAULT_DEVICE_ERROR = 4     /* an ack with an error result */
};

typedef struct kneectl_reference_params {
  uint32_t type;           /* KNEECTL_REFERENCE_* */
  float target_rad;        /* ramp_hold, ramp */
  float ramp_s;            /* ramp_hold */
  float slope_rad_s;       /* ramp */
  float offset_rad;        /* sine */
  float amplitude_rad;     /* sine */
  float frequency_hz;      /* sine */
} kneectl_reference_params;


/* Gains and output limits. The PID options (anti-windup, integral clamp,
 * derivative filter, derivative on measurement; docs/pid.md) are in
 * kneectl_options (kneectl_init_with_options); kneectl_init() leaves them off,
 * the paper's PID. */
typedef struct kneectl_pid_params {
  float kp;          /* output per rad */
  float ki;          /* output per rad·s */
  float kd;          /* output per rad/s */
  float output_min;  /* -INFINITY for none */
  float output_max;  /* +INFINITY for none */
} kneectl_pid_params;

typedef struct kneectl_scheduler_params {
  uint32_t type;            /* KNEECTL_SCHEDULER_* */
  float fatigue_threshold;  /* μ_th in [0, 1] */
  uint64_t dwell_ticks;     /* τ in ticks */
  uint64_t period_ticks;    /* T in ticks, > 0 */
} kneectl_scheduler_params;

/* The controller's copy of the muscle model (its fatigue observer). */
typedef struct kneectl_observer_params {
  float activation_tau_s;  /* T_a */
  float fatigue_tau_s;     /* T_f */
  float recovery_tau_s;    /* T_r */
  float mu_min;            /* μ_min in (0, 1) */
  uint32_t substeps;       /* RK4 steps per tick, >= 1 */
} kneectl_observer_params;

typedef struct kneectl_stimulator_params {
  float threshold_current_mA;   /* I_t */
  float saturation_current_mA;  /* I_s > I_t, <= 130 mA */
} kneectl_stimulator_params;

/* The safety supervisor's limits (the C++ SafetyConfig<float>); θ is
 * positive in extension. The one list of them: it declares this struct and
 * drives the C++ conversions (include/kneectl/kneectl_fields.hpp), the parameter block
 * and the firmware probe. X(type, name): the C++ member has the same name.
 * Append only (the layout is ABI); the ranges are SafetyConfig::validate()'s
 * (docs/config.md). */
#define KNEECTL_SAFETY_PARAMS_FIELDS(X)                                                          \
  X(float, max_current_mA)         /* stimulation cap, (0, 130] mA, >= threshold_current_mA */ \
  X(float, max_torque_Nm)          /* cap on |motor torque|, > 0 */                             \
  X(float, max_torque_rate_Nm_s)   /* torque slew limit, > 0; +INFINITY = off */                \
  X(float, theta_min_rad)          /* range of motion: commands driving further out are cut; */ \
  X(float, theta_max_rad)          /*   past it by more than the margin is a fault */           \
  X(float, theta_margin_rad)       /* >= 0 */                                                   \
  X(float, max_speed_rad_s)        /* |θ̇| above it is a fault, > 0 */                           \
  X(float, max_step_rad)           /* a larger change per tick is a sensor fault, > 0 */        \
  X(uint32_t, max_repeated_samples) /* ticks the sample sequence may repeat */                  \
  X(uint32_t, max_missing_samples) /* samples the sequence may skip at once */                  \
  X(uint32_t, max_missed_ticks)    /* missed ticks reported at once, <= 100 */                  \
  X(float, fault_damping_Nm_s_rad) /* torque −b·θ̇ while faulted (bounded by max_torque_Nm); 0 = off */ \
  X(float, max_fault_damping_torque_Nm) /* cap on that torque, [0, 200]; 0 = off (max_torque_Nm alone) */
#define KNEECTL_DECLARE_FIELD(type, name) type name;
typedef struct kneectl_safety_params {
  KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_DECLARE_FIELD)
} kneectl_safety_params;

/* Controller configuration (the C++ ControllerConfig<float>). Fill it with
 * kneectl_default_params(), then change fields. */
typedef struct kneectl_params {
  uint32_t struct_size;          /* sizeof(kneectl_params); set by kneectl_default_params() */
  float rate_hz;
  kneectl_reference_params reference;
  kneectl_pid_params motor_pid;  /* output in N·m */
  kneectl_pid_params fes_pid;    /* output u, limits within [0, 1] */
  uint32_t transfer;             /* KNEECTL_TRANSFER_* */
  kneectl_scheduler_params scheduler;
  kneectl_observer_params observer;
  kneectl_stimulator_params stimulator;
  kneectl_safety_params safety;
} kneectl_params;

/* One tick's input from the sensor side (the C++ SensorSample<float>). */
typedef struct kneectl_sample {
  float theta_rad;         /* measured knee angle */
  uint32_t sequence;       /* the sensor's sample counter (wraps); checked if has_sequence */
  uint32_t has_sequence;   /* nonzero: check sequence for repeats and gaps */
  uint32_t missed_ticks;   /* ticks not run since the previous tick (overruns) */
  uint32_t emergency_stop; /* nonzero: the stop input is asserted (a fault) */
} kneectl_sample;

/* One tick's output. The inactive actuator's command is exactly 0, with one
 * exception: with a finite safety.max_torque_rate_Nm_s the motor torque in FES
 * mode ramps to 0 at that rate from the last applied torque (after a
 * motor -> FES switch, or after a clear that followed a damping torque),
 * with KNEECTL_STATUS_TORQUE_RATE_LIMITED set; u_fes in motor mode is always
 * exactly 0. While faulted both are 0 (or the configured damping torque). */
typedef struct kneectl_command {
  uint64_t tick;
  uint64_t stage;            /* PDT stage p (0 for the other schedulers) */
  float reference_rad;
  float error_rad;           /* r − θ */
  float motor_torque_Nm;
  float u_fes;               /* stimulation level in [0, 1] */
  float current_mA;          /* eq 4, capped; 0 when the stimulator is off */
  float fatigue_estimate;    /* μ̂ before this tick's stimulation */
  uint32_t mode;             /* KNEECTL_MODE_* */
  uint32_t status;           /* KNEECTL_STATUS_* bits */
  uint32_t fault;            /* KNEECTL_FAULT_*: the latched cause, NONE while driving */
} kneectl_command;

/* ---- Options beyond the paper (kneectl_init_with_options) -------------------
 * Added to API v1 without changing kneectl_params: everything below is new
 * types and functions, so a v1 caller that never uses them is unaffected.
 * kneectl_default_options() gives the paper's behaviour (kneectl_init()'s). */

/* PID integrator protection and derivative options (docs/pid.md). */
enum {
  KNEECTL_ANTI_WINDUP_NONE = 0,                    /* the paper's plain PID */
  KNEECTL_ANTI_WINDUP_CONDITIONAL_INTEGRATION = 1, /* no increment that pushes a limited output further out */
  KNEECTL_ANTI_WINDUP_BACK_CALCULATION = 2         /* (u_sat − u) fed back with tracking_time_constant_s */
};
enum { KNEECTL_DERIVATIVE_ON_ERROR = 0, KNEECTL_DERIVATIVE_ON_MEASUREMENT = 1 };

/* Motor <-> FES hand-over (docs/model.md section 10). */
enum { KNEECTL_HANDOVER_INSTANT = 0, KNEECTL_HANDOVER_BLEND = 1 };

/* Where μ̂ comes from: the open-loop observer (the paper) or the estimator
 * corrected by the measured angle (docs/model.md section 11). */
enum { KNEECTL_FATIGUE_SOURCE_OBSERVER = 0, KNEECTL_FATIGUE_SOURCE_ESTIMATOR = 1 };

/* X(type, name): the C++ PidConfig member has the same name (as
 * KNEECTL_SAFETY_PARAMS_FIELDS). */
#define KNEECTL_PID_OPTIONS_FIELDS(X)                                                                 \
  X(uint32_t, anti_windup)         /* KNEECTL_ANTI_WINDUP_* */                                        \
  X(float, tracking_time_constant_s) /* back-calculation T_t, >= 0; 0: sqrt(kd/ki), else kp/ki */    \
  X(float, integral_min)           /* clamp of ki·∫e dt in output units, <= 0; -INFINITY: none */    \
  X(float, integral_max)           /* >= 0; +INFINITY: none */                                        \
  X(float, derivative_filter_tau_s) /* first-order filter on the D input, >= 0; 0: off */            \
  X(uint32_t, derivative_on)       /* KNEECTL_DERIVATIVE_ON_* */
typedef struct kneectl_pid_options {
  KNEECTL_PID_OPTIONS_FIELDS(KNEECTL_DECLARE_FIELD)
} kneectl_pid_options;

/* The controller's model of the patient (the knee_sim keys controller.model.*):
 * used by the feed-forward, the blend's inverse muscle model and the
 * estimator. The muscle's time constants are params.observer's. Default: the
 * paper plant (config/paper.yaml). */
typedef struct kneectl_model_params {
  float mass_kg, com_distance_m, inertia_kgm2, gravity_mps2, theta_eq_rad; /* shank (eq 1) */
  float phi0_rad, d1, d2, d3, d4, d5, d6;                                  /* passive torque (eq 2) */
  float c0, c1, c2, c3;                                                    /* muscle torque (eq 3) */
} kneectl_model_params;

/* The fatigue estimator's tuning (kneectl_options.estimator; the C++
 * FatigueEstimatorConfig<float>, docs/model.md section 11), used when
 * fatigue_source is KNEECTL_FATIGUE_SOURCE_ESTIMATOR. X(type, name): the C++
 * member has the same name (as KNEECTL_SAFETY_PARAMS_FIELDS). Append only. */
#define KNEECTL_ESTIMATOR_OPTIONS_FIELDS(X)                                                     \
  X(float, angle_noise_rad)             /* σ of the measured angle, > 0 */                      \
  X(float, torque_noise_Nm_sqrt_s)      /* unmodelled joint torque, >= 0 */                     \
  X(float, activation_noise_per_sqrt_s) /* eq 6's error, >= 0 */                                \
  X(float, fatigue_noise_per_sqrt_s)    /* eq 5's fatigue term's error (at α = 1), >= 0 */      \
  X(float, recovery_noise_per_sqrt_s)   /* eq 5's recovery term's error, >= 0 */                \
  X(float, strength_noise_per_sqrt_s)   /* drift of the patient's strength, >= 0 */             \
  X(float, initial_strength_std)        /* σ of the strength scale at the start, >= 0 */          \
  X(float, disturbance_noise_Nm_per_sqrt_s) /* random walk of a joint torque bias, >= 0; 0 = off */
typedef struct kneectl_estimator_options {
  KNEECTL_ESTIMATOR_OPTIONS_FIELDS(KNEECTL_DECLARE_FIELD)
} kneectl_estimator_options;

typedef struct kneectl_options {
  uint32_t struct_size;            /* sizeof(kneectl_options); set by kneectl_default_options() */
  float recovery_threshold;        /* μ_rec of KNEECTL_SCHEDULER_HYSTERESIS, in (fatigue_threshold, 1] */
  kneectl_pid_options motor_pid;
  kneectl_pid_options fes_pid;
  uint32_t handover_type;          /* KNEECTL_HANDOVER_* */
  uint32_t feedforward;            /* nonzero: gravity + passive torque at the reference, to both loops */
  float preactivate_s;             /* blend: FES starts this long before a known motor->FES boundary */
  float fade_s;                    /* blend: the outgoing actuator fades to 0 over this window */
  uint32_t fatigue_source;         /* KNEECTL_FATIGUE_SOURCE_* */
  kneectl_model_params model;
  kneectl_estimator_options estimator; /* API v4 (issue 24) */
} kneectl_options;

/* Storage for one controller, sized and aligned for the C++ object it holds
 * (checked at compile time in kneectl_c.cpp). Treat as opaque.
 * API version 3 (issue 19): 4096 B on the host, room for the features that
 * follow without another break (HybridController<float> is about 1 KiB). A
 * firmware build, which compiles kneectl_c.cpp itself, may define
 * KNEECTL_CONTROLLER_STORAGE_BYTES to what its configuration needs (the
 * firmware of firmware/ uses 768 B: no estimator); a static_assert in
 * kneectl_c.cpp refuses a size the controller does not fit in. It must be the
 * same for every file of one image, the library included: a caller built with
 * another size than the library it links would hand it a storage of the wrong
 * size. So a size of one's own needs KNEECTL_STORAGE_BUILT_FROM_SOURCE as well
 * (the library compiled into the same image, as firmware/ does); the installed
 * libkneectl is built with the default. */
#if defined(KNEECTL_CONTROLLER_STORAGE_BYTES) && !defined(KNEECTL_STORAGE_BUILT_FROM_SOURCE)
#error "KNEECTL_CONTROLLER_STORAGE_BYTES differs from the installed library's 4096 only when kneectl_c.cpp is compiled into the same image: define KNEECTL_STORAGE_BUILT_FROM_SOURCE too"
#endif
#ifndef KNEECTL_CONTROLLER_STORAGE_BYTES
#define KNEECTL_CONTROLLER_STORAGE_BYTES 4096
#endif
typedef struct kneectl_controller {
  union {
    unsigned char bytes[KNEECTL_CONTROLLER_STORAGE_BYTES];
    uint64_t align_u64;
    double align_double;
    void* align_pointer;
  } storage;
  uint32_t initialized; /* set by kneectl_init() */
} kneectl_controller;

/* The library's KNEECTL_API_VERSION. */
uint32_t kneectl_api_version(void);

/* The paper scenario's controller (config/paper.yaml, spec §4–5) with the
 * default safety limits; sets struct_size. */
void kneectl_default_params(kneectl_params* params);

/* Checks params without constructing anything. On KNEECTL_ERROR_INVALID_PARAMS
 * or KNEECTL_ERROR_STRUCT_SIZE and non-NULL field/expected, points them at
 * static strings: the C field path ("struct_size", "safety.max_torque_Nm",
 * ...) and what was expected. */
kneectl_error kneectl_validate_params(const kneectl_params* params, const char** field, const char** expected);

/* Validates params and constructs the controller in ctrl at tick 0. On error
 * ctrl is left not initialised.
 * The latch survives a re-init: if ctrl held a latched fault (or remembers
 * one from a failed re-init), the new controller starts with that fault
 * latched, and only kneectl_clear_fault() on a valid sample, or
 * kneectl_power_on_reset(), ends it. Storage that never held a controller
 * (zeroed, as a static is at power-on) starts unlatched.
 * So zero the storage before its first init (a static, `= {0}` or memset):
 * uninitialised stack storage that still holds an old, faulted controller
 * (a reused stack slot) starts latched with that controller's fault. */
kneectl_error kneectl_init(kneectl_controller* ctrl, const kneectl_params* params);

/* Back to tick 0 with the same params: integrators, observer and scheduler
 * restart. A latched fault is kept (its tick becomes 0): a reset is not a
 * way around kneectl_clear_fault(). */
kneectl_error kneectl_reset(kneectl_controller* ctrl);

/* POWER-ON ONLY: kneectl_reset() that also forgets a latched fault, or, on
 * a controller that is not initialised, the fault a failed re-init left
 * remembered, so that the next kneectl_init() starts unlatched. Call it at
 * power-on or after a person has checked the patient and the hardware; never
 * as a way to resume after a fault (that is kneectl_clear_fault()). */
kneectl_error kneectl_power_on_reset(kneectl_controller* ctrl);

/* One control period: the full sample in, commands out. A fault found in the
 * sample already gives the safe outputs in this command.
 * Every error return (NULL pointer, not initialised) writes the safe command
 * into a non-NULL command: 0 mA, 0 N·m, status KNEECTL_STATUS_FAULT, fault
 * the latched cause or KNEECTL_FAULT_INVALID_CALL. A NULL sample on an
 * initialised controller latches KNEECTL_FAULT_INVALID_CALL. The same holds
 * for kneectl_tick(). */
kneectl_error kneectl_tick_sample(kneectl_controller* ctrl, const kneectl_sample* sample,
                                  kneectl_command* command);

/* One control period on a bare angle θ in rad: no sequence, no missed ticks,
 * stop not asserted. */
kneectl_error kneectl_tick(kneectl_controller* ctrl, float theta_rad, kneectl_command* command);

/* The latched fault: cause (KNEECTL_FAULT_*) and the tick it latched on
 * (0 with KNEECTL_FAULT_NONE). Either pointer may be NULL. */
kneectl_error kneectl_fault(const kneectl_controller* ctrl, uint32_t* cause, uint64_t* tick);

/* Latches KNEECTL_FAULT_EMERGENCY_STOP now (unless a fault is latched
 * already); the next tick commands the safe state. */
kneectl_error kneectl_emergency_stop(kneectl_controller* ctrl);

/* Leaves the fault state if sample is valid (finite, within the range plus
 * margin, stop released): KNEECTL_OK, also when no fault was latched. Else
 * KNEECTL_ERROR_CLEAR_REFUSED, the fault kept and, if blocking_cause is not
 * NULL, *blocking_cause = what blocks it (KNEECTL_FAULT_*; NONE on success).
 * The fatigue estimate is kept; both loops restart bumplessly. */
kneectl_error kneectl_clear_fault(kneectl_controller* ctrl, const kneectl_sample* sample, uint32_t* blocking_cause);

/* The fatigue estimate μ̂ now. */
kneectl_error kneectl_fatigue_estimate(const kneectl_controller* ctrl, float* mu);

/* Seeds μ̂ and the observer's activation (a session resumed after a reset,
 * e.g. from a value saved with kneectl_fatigue_estimate()). μ in
 * [observer.mu_min, 1] and activation in [0, 1], else
 * KNEECTL_ERROR_OUT_OF_RANGE and nothing changes. */
kneectl_error kneectl_seed_fatigue_estimate(kneectl_controller* ctrl, float mu, float activation);

/* Like kneectl_init() (the latch survives it the same way), but μ̂ comes from the fatigue estimator (issue 15;
 * knee_sim's controller.fatigue_source: estimator) instead of the open-loop
 * observer: a Kalman filter on the paper's patient model, with
 * params->observer's muscle time constants, corrected every tick by the
 * measured angle, with the default tuning (docs/model.md section 11). */
kneectl_error kneectl_init_estimator(kneectl_controller* ctrl, const kneectl_params* params);

/* The standard deviation of μ̂ now. The estimator's; NAN after
 * kneectl_init(), whose open-loop observer has no uncertainty estimate. */
kneectl_error kneectl_fatigue_std(const kneectl_controller* ctrl, float* std_dev);

/* The paper's behaviour: no anti-windup, instant hand-over, no feed-forward,
 * the observer, the paper plant as the model, recovery_threshold 0.98. */
void kneectl_default_options(kneectl_options* options);

/* As kneectl_validate_params() for params together with options; option
 * fields are named "options.<path>", e.g. "options.motor_pid.integral_min",
 * "options.recovery_threshold", "options.model.mass_kg". A wrong
 * options->struct_size is KNEECTL_ERROR_STRUCT_SIZE ("options.struct_size"). */
kneectl_error kneectl_validate_options(const kneectl_params* params, const kneectl_options* options,
                                       const char** field, const char** expected);

/* kneectl_init() with options; kneectl_init(ctrl, p) is
 * kneectl_init_with_options(ctrl, p, &defaults). A latched fault survives
 * it as it survives kneectl_init(). */
kneectl_error kneectl_init_with_options(kneectl_controller* ctrl, const kneectl_params* params,
                                        const kneectl_options* options);

/* ---- The stimulator (issue 22, docs/stimulator.md) ---------------------------
 * The pulse a command's current becomes on the stimulator: a charge-balanced
 * biphasic pulse (+current for pulse_width_us, 0 for interphase_us, −current
 * for pulse_width_us) every period_ms on channel. The C controller uses the
 * stimulation defaults (channel 1, 40 Hz, 300 µs, 100 µs, no ramp). */
typedef struct kneectl_stimulation {
  uint32_t channel;      /* 1 … 8 */
  uint32_t ramp_pulses;  /* the device's onset ramp, 0 … 15 */
  float current_mA;      /* 0: channel off */
  float pulse_width_us;
  float interphase_us;
  float period_ms;
} kneectl_stimulation;

/* The pulse for command (from kneectl_tick*()). */
kneectl_error kneectl_stimulation_of(const kneectl_controller* ctrl, const kneectl_command* command,
                                     kneectl_stimulation* pulse);

/* The stimulator failed (KNEECTL_STIM_FAULT_*, not NONE; else
 * KNEECTL_ERROR_OUT_OF_RANGE). Latched until kneectl_clear_stimulator_fault()
 * or kneectl_reset(); the first cause is kept. From the next tick the current
 * is 0 mA and the motor holds the knee, starting from the estimated FES torque
 * (KNEECTL_STATUS_DEGRADED); a later sensor or motor fault still ends in
 * 0 mA / 0 N·m. */
kneectl_error kneectl_report_stimulator_fault(kneectl_controller* ctrl, uint32_t cause);

/* The latched stimulator fault (KNEECTL_STIM_FAULT_*). */
kneectl_error kneectl_stimulator_fault(const kneectl_controller* ctrl, uint32_t* cause);

/* Ends a take-over: the stimulator works again. */
kneectl_error kneectl_clear_stimulator_fault(kneectl_controller* ctrl);

#ifdef __cplusplus
}
#endif

#endif /* KNEECTL_KNEECTL_H */
