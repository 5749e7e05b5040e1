// The C API v1 of include/kneectl/kneectl.h over HybridController<float>. The
// same file is compiled for the host (library kneectl_c) and for the firmware
// (firmware/CMakeLists.txt). Field-by-field copies only: kneectl_default_params
// reads ControllerConfig<float>{} so the paper's values and the safety
// defaults live in one place.
#include "kneectl/kneectl.h"

#include <cstddef>
#include <new>
#include <type_traits>

#include "kneectl/controller.hpp"

namespace {

using Controller = kneectl::HybridController<float>;
using Config = kneectl::ControllerConfig<float>;

constexpr std::uint32_t initialized_magic = 0x4B4E4545u;  // "KNEE"
// A controller that is not initialised but remembers a latched fault (a
// failed re-init of a faulted controller): this value's top 24 bits, the
// cause in the low byte. The next successful init starts latched with it.
constexpr std::uint32_t remembered_fault_magic = 0x4B4E4600u;  // "KNF"
constexpr std::uint32_t remembered_fault_mask = 0xFFFFFF00u;

// ---- storage ----------------------------------------------------------------
// kneectl_controller's size is ABI: the controller may grow inside it without
// a version bump. The fatigue estimator of issue 15 (its EKF state, 124 B,
// and its model, 144 B) spent the 320 B reserve that was kept for it:
// HybridController<float> was 984 B on x86-64; issue 13's table reference
// (the reference config's pointer to a caller-owned table) took it to
// 1000 B, leaving 24 B, which is this reserve. The next growth past it means
// a larger KNEECTL_CONTROLLER_STORAGE_BYTES and a new KNEECTL_API_VERSION.
// Issue 22's stimulation config, current slew limit and pulse limiter took
// it to 1048 B: the storage is 1280 B from API version 2 (232 B reserve).
constexpr std::size_t storage_reserve_bytes = 24;
static_assert(sizeof(Controller) <= KNEECTL_CONTROLLER_STORAGE_BYTES,
              "KNEECTL_CONTROLLER_STORAGE_BYTES too small for HybridController<float>");
static_assert(sizeof(Controller) + storage_reserve_bytes <= KNEECTL_CONTROLLER_STORAGE_BYTES,
              "HybridController<float> ate the storage reserve: raise the storage and the API version");
static_assert(alignof(Controller) <= alignof(decltype(kneectl_controller::storage)),
              "kneectl_controller storage under-aligned for HybridController<float>");
static_assert(std::is_trivially_destructible_v<Controller>, "storage is reused without a destructor call");
// The run state a controller carries between ticks (what must survive in RAM):
// 128 B before the fatigue estimator, whose estimate and covariance add 124 B.
static_assert(sizeof(kneectl::ControllerState<float>) <= 256, "controller run state grew");

// ---- layout (ABI) -------------------------------------------------------------
// Every struct's size and every field's offset, identical on the targets
// (AAPCS Cortex-M, x86-64, AArch64: uint64_t 8-aligned); the structs have no
// interior padding. A change here is an ABI change: append fields only and
// bump KNEECTL_API_VERSION.
static_assert(KNEECTL_API_VERSION == 2u, "layout below is API version 2 (v1 + issue 22: storage 1280 B)");
#define KNEECTL_AT(type, field, offset) static_assert(offsetof(type, field) == (offset), #type "." #field)
static_assert(sizeof(kneectl_reference_params) == 28);
KNEECTL_AT(kneectl_reference_params, type, 0);
KNEECTL_AT(kneectl_reference_params, target_rad, 4);
KNEECTL_AT(kneectl_reference_params, ramp_s, 8);
KNEECTL_AT(kneectl_reference_params, slope_rad_s, 12);
KNEECTL_AT(kneectl_reference_params, offset_rad, 16);
KNEECTL_AT(kneectl_reference_params, amplitude_rad, 20);
KNEECTL_AT(kneectl_reference_params, frequency_hz, 24);
static_assert(sizeof(kneectl_pid_params) == 20);
KNEECTL_AT(kneectl_pid_params, kp, 0);
KNEECTL_AT(kneectl_pid_params, ki, 4);
KNEECTL_AT(kneectl_pid_params, kd, 8);
KNEECTL_AT(kneectl_pid_params, output_min, 12);
KNEECTL_AT(kneectl_pid_params, output_max, 16);
static_assert(sizeof(kneectl_scheduler_params) == 24);
KNEECTL_AT(kneectl_scheduler_params, type, 0);
KNEECTL_AT(kneectl_scheduler_params, fatigue_threshold, 4);
KNEECTL_AT(kneectl_scheduler_params, dwell_ticks, 8);
KNEECTL_AT(kneectl_scheduler_params, period_ticks, 16);
static_assert(sizeof(kneectl_observer_params) == 20);
KNEECTL_AT(kneectl_observer_params, activation_tau_s, 0);
KNEECTL_AT(kneectl_observer_params, fatigue_tau_s, 4);
KNEECTL_AT(kneectl_observer_params, recovery_tau_s, 8);
KNEECTL_AT(kneectl_observer_params, mu_min, 12);
KNEECTL_AT(kneectl_observer_params, substeps, 16);
static_assert(sizeof(kneectl_stimulator_params) == 8);
KNEECTL_AT(kneectl_stimulator_params, threshold_current_mA, 0);
KNEECTL_AT(kneectl_stimulator_params, saturation_current_mA, 4);
static_assert(sizeof(kneectl_safety_params) == 48);
KNEECTL_AT(kneectl_safety_params, max_current_mA, 0);
KNEECTL_AT(kneectl_safety_params, max_torque_Nm, 4);
KNEECTL_AT(kneectl_safety_params, max_torque_rate_Nm_s, 8);
KNEECTL_AT(kneectl_safety_params, theta_min_rad, 12);
KNEECTL_AT(kneectl_safety_params, theta_max_rad, 16);
KNEECTL_AT(kneectl_safety_params, theta_margin_rad, 20);
KNEECTL_AT(kneectl_safety_params, max_speed_rad_s, 24);
KNEECTL_AT(kneectl_safety_params, max_step_rad, 28);
KNEECTL_AT(kneectl_safety_params, max_repeated_samples, 32);
KNEECTL_AT(kneectl_safety_params, max_missing_samples, 36);
KNEECTL_AT(kneectl_safety_params, max_missed_ticks, 40);
KNEECTL_AT(kneectl_safety_params, fault_damping_Nm_s_rad, 44);
static_assert(sizeof(kneectl_params) == 184);  // 180 B of fields + tail padding to 8
KNEECTL_AT(kneectl_params, struct_size, 0);    // first, in every version
KNEECTL_AT(kneectl_params, rate_hz, 4);
KNEECTL_AT(kneectl_params, reference, 8);
KNEECTL_AT(kneectl_params, motor_pid, 36);
KNEECTL_AT(kneectl_params, fes_pid, 56);
KNEECTL_AT(kneectl_params, transfer, 76);
KNEECTL_AT(kneectl_params, scheduler, 80);
KNEECTL_AT(kneectl_params, observer, 104);
KNEECTL_AT(kneectl_params, stimulator, 124);
KNEECTL_AT(kneectl_params, safety, 132);
static_assert(sizeof(kneectl_sample) == 20);
KNEECTL_AT(kneectl_sample, theta_rad, 0);
KNEECTL_AT(kneectl_sample, sequence, 4);
KNEECTL_AT(kneectl_sample, has_sequence, 8);
KNEECTL_AT(kneectl_sample, missed_ticks, 12);
KNEECTL_AT(kneectl_sample, emergency_stop, 16);
static_assert(sizeof(kneectl_command) == 56);  // 52 B of fields + tail padding to 8
KNEECTL_AT(kneectl_command, tick, 0);
KNEECTL_AT(kneectl_command, stage, 8);
KNEECTL_AT(kneectl_command, reference_rad, 16);
KNEECTL_AT(kneectl_command, error_rad, 20);
KNEECTL_AT(kneectl_command, motor_torque_Nm, 24);
KNEECTL_AT(kneectl_command, u_fes, 28);
KNEECTL_AT(kneectl_command, current_mA, 32);
KNEECTL_AT(kneectl_command, fatigue_estimate, 36);
KNEECTL_AT(kneectl_command, mode, 40);
KNEECTL_AT(kneectl_command, status, 44);
KNEECTL_AT(kneectl_command, fault, 48);
static_assert(sizeof(kneectl_pid_options) == 24);
KNEECTL_AT(kneectl_pid_options, anti_windup, 0);
KNEECTL_AT(kneectl_pid_options, tracking_time_constant_s, 4);
KNEECTL_AT(kneectl_pid_options, integral_min, 8);
KNEECTL_AT(kneectl_pid_options, integral_max, 12);
KNEECTL_AT(kneectl_pid_options, derivative_filter_tau_s, 16);
KNEECTL_AT(kneectl_pid_options, derivative_on, 20);
static_assert(sizeof(kneectl_model_params) == 64);
KNEECTL_AT(kneectl_model_params, mass_kg, 0);
KNEECTL_AT(kneectl_model_params, phi0_rad, 20);
KNEECTL_AT(kneectl_model_params, c0, 48);
KNEECTL_AT(kneectl_model_params, c3, 60);
static_assert(sizeof(kneectl_options) == 140);
KNEECTL_AT(kneectl_options, struct_size, 0);
KNEECTL_AT(kneectl_options, recovery_threshold, 4);
KNEECTL_AT(kneectl_options, motor_pid, 8);
KNEECTL_AT(kneectl_options, fes_pid, 32);
KNEECTL_AT(kneectl_options, handover_type, 56);
KNEECTL_AT(kneectl_options, feedforward, 60);
KNEECTL_AT(kneectl_options, preactivate_s, 64);
KNEECTL_AT(kneectl_options, fade_s, 68);
KNEECTL_AT(kneectl_options, fatigue_source, 72);
KNEECTL_AT(kneectl_options, model, 76);
static_assert(sizeof(kneectl_controller) == KNEECTL_CONTROLLER_STORAGE_BYTES + 8);
KNEECTL_AT(kneectl_controller, storage, 0);
KNEECTL_AT(kneectl_controller, initialized, KNEECTL_CONTROLLER_STORAGE_BYTES);
#undef KNEECTL_AT

// ---- codes shared with the core -------------------------------------------------
namespace st = kneectl::status;
static_assert(KNEECTL_STATUS_MEASUREMENT_NOT_FINITE == st::measurement_not_finite);
static_assert(KNEECTL_STATUS_OUTPUT_NOT_FINITE == st::output_not_finite);
static_assert(KNEECTL_STATUS_FES_SATURATED == st::fes_saturated);
static_assert(KNEECTL_STATUS_MODE_CHANGED == st::mode_changed);
static_assert(KNEECTL_STATUS_FAULT == st::fault);
static_assert(KNEECTL_STATUS_CURRENT_LIMITED == st::current_limited);
static_assert(KNEECTL_STATUS_TORQUE_LIMITED == st::torque_limited);
static_assert(KNEECTL_STATUS_TORQUE_RATE_LIMITED == st::torque_rate_limited);
static_assert(KNEECTL_STATUS_RANGE_LIMITED == st::range_limited);
static_assert(KNEECTL_STATUS_SAMPLE_REPEATED == st::sample_repeated);
static_assert(KNEECTL_STATUS_TICKS_MISSED == st::ticks_missed);
static_assert(KNEECTL_STATUS_HANDOVER == st::handover);
using kneectl::FaultCause;
constexpr int code(FaultCause f) noexcept { return static_cast<int>(f); }
static_assert(KNEECTL_FAULT_NONE == code(FaultCause::none));
static_assert(KNEECTL_FAULT_EMERGENCY_STOP == code(FaultCause::emergency_stop));
static_assert(KNEECTL_FAULT_MEASUREMENT_NOT_FINITE == code(FaultCause::measurement_not_finite));
static_assert(KNEECTL_FAULT_MEASUREMENT_JUMP == code(FaultCause::measurement_jump));
static_assert(KNEECTL_FAULT_SAMPLE_REPEATED == code(FaultCause::sample_repeated));
static_assert(KNEECTL_FAULT_SAMPLES_MISSING == code(FaultCause::samples_missing));
static_assert(KNEECTL_FAULT_TICKS_MISSED == code(FaultCause::ticks_missed));
static_assert(KNEECTL_FAULT_THETA_OUT_OF_RANGE == code(FaultCause::theta_out_of_range));
static_assert(KNEECTL_FAULT_SPEED_LIMIT == code(FaultCause::speed_limit));
static_assert(KNEECTL_FAULT_OUTPUT_NOT_FINITE == code(FaultCause::output_not_finite));
static_assert(KNEECTL_FAULT_ESTIMATE_NOT_FINITE == code(FaultCause::estimate_not_finite));
static_assert(KNEECTL_FAULT_SAMPLE_INCONSISTENT == code(FaultCause::sample_inconsistent));
static_assert(KNEECTL_FAULT_INVALID_CALL == code(FaultCause::invalid_call));
static_assert(KNEECTL_FAULT_STIMULATOR == code(FaultCause::stimulator));
static_assert(KNEECTL_STATUS_DEGRADED == st::degraded);
static_assert(KNEECTL_STATUS_PULSE_LIMITED == st::pulse_limited);
static_assert(KNEECTL_STATUS_CURRENT_RATE_LIMITED == st::current_rate_limited);
static_assert(KNEECTL_STIM_FAULT_ELECTRODE_ERROR == static_cast<int>(kneectl::StimulatorFault::electrode_error));
static_assert(KNEECTL_STIM_FAULT_LINK_LOST == static_cast<int>(kneectl::StimulatorFault::link_lost));
static_assert(KNEECTL_STIM_FAULT_BAD_REPLY == static_cast<int>(kneectl::StimulatorFault::bad_reply));
static_assert(KNEECTL_STIM_FAULT_DEVICE_ERROR == static_cast<int>(kneectl::StimulatorFault::device_error));
static_assert(sizeof(kneectl_stimulation) == 24);
// The C API cannot set the stimulation config: its defaults must keep every
// pulse limit at any cap the C API allows (≤ 130 mA), which is what lets the
// firmware build leave the per-tick pulse limits out (stimulation.hpp).
static_assert(kneectl::StimulationConfig<float>{}.validate(130.0f).ok(),
              "the default stimulation config breaks a pulse limit at 130 mA");
static_assert(KNEECTL_MODE_MOTOR == static_cast<int>(kneectl::Mode::motor));
static_assert(KNEECTL_MODE_FES == static_cast<int>(kneectl::Mode::fes));
static_assert(KNEECTL_REFERENCE_RAMP_HOLD == static_cast<int>(kneectl::ReferenceType::ramp_hold));
static_assert(KNEECTL_REFERENCE_RAMP == static_cast<int>(kneectl::ReferenceType::ramp));
static_assert(KNEECTL_REFERENCE_SINE == static_cast<int>(kneectl::ReferenceType::sine));
static_assert(KNEECTL_SCHEDULER_PDT == static_cast<int>(kneectl::SchedulerType::pdt));
static_assert(KNEECTL_SCHEDULER_FES_ONLY == static_cast<int>(kneectl::SchedulerType::fes_only));
static_assert(KNEECTL_SCHEDULER_ROBOT_ONLY == static_cast<int>(kneectl::SchedulerType::robot_only));
static_assert(KNEECTL_SCHEDULER_HYSTERESIS == static_cast<int>(kneectl::SchedulerType::hysteresis));
static_assert(KNEECTL_ANTI_WINDUP_NONE == static_cast<int>(kneectl::AntiWindup::none));
static_assert(KNEECTL_ANTI_WINDUP_CONDITIONAL_INTEGRATION == static_cast<int>(kneectl::AntiWindup::conditional_integration));
static_assert(KNEECTL_ANTI_WINDUP_BACK_CALCULATION == static_cast<int>(kneectl::AntiWindup::back_calculation));
static_assert(KNEECTL_DERIVATIVE_ON_ERROR == static_cast<int>(kneectl::DerivativeOn::error));
static_assert(KNEECTL_DERIVATIVE_ON_MEASUREMENT == static_cast<int>(kneectl::DerivativeOn::measurement));
static_assert(KNEECTL_HANDOVER_INSTANT == static_cast<int>(kneectl::HandoverType::instant));
static_assert(KNEECTL_HANDOVER_BLEND == static_cast<int>(kneectl::HandoverType::blend));
static_assert(KNEECTL_TRANSFER_HOLD == static_cast<int>(kneectl::TransferPolicy::hold));
static_assert(KNEECTL_TRANSFER_RESET == static_cast<int>(kneectl::TransferPolicy::reset));

// ---- conversions ------------------------------------------------------------------
kneectl_pid_params to_c(const kneectl::PidConfig<float>& p) noexcept {
  return {p.gains.kp, p.gains.ki, p.gains.kd, p.output_min, p.output_max};
}

kneectl::PidConfig<float> from_c(const kneectl_pid_params& p) noexcept {
  return {{p.kp, p.ki, p.kd}, p.output_min, p.output_max};
}

kneectl_safety_params to_c(const kneectl::SafetyConfig<float>& s) noexcept {
  kneectl_safety_params p{};
  p.max_current_mA = s.max_current_mA;
  p.max_torque_Nm = s.max_torque_Nm;
  p.max_torque_rate_Nm_s = s.max_torque_rate_Nm_s;
  p.theta_min_rad = s.theta_min_rad;
  p.theta_max_rad = s.theta_max_rad;
  p.theta_margin_rad = s.theta_margin_rad;
  p.max_speed_rad_s = s.max_speed_rad_s;
  p.max_step_rad = s.max_step_rad;
  p.max_repeated_samples = s.max_repeated_samples;
  p.max_missing_samples = s.max_missing_samples;
  p.max_missed_ticks = s.max_missed_ticks;
  p.fault_damping_Nm_s_rad = s.fault_damping_Nm_s_rad;
  return p;
}

kneectl::SafetyConfig<float> from_c(const kneectl_safety_params& p) noexcept {
  kneectl::SafetyConfig<float> s{};
  s.max_current_mA = p.max_current_mA;
  s.max_torque_Nm = p.max_torque_Nm;
  s.max_torque_rate_Nm_s = p.max_torque_rate_Nm_s;
  s.theta_min_rad = p.theta_min_rad;
  s.theta_max_rad = p.theta_max_rad;
  s.theta_margin_rad = p.theta_margin_rad;
  s.max_speed_rad_s = p.max_speed_rad_s;
  s.max_step_rad = p.max_step_rad;
  s.max_repeated_samples = p.max_repeated_samples;
  s.max_missing_samples = p.max_missing_samples;
  s.max_missed_ticks = p.max_missed_ticks;
  s.fault_damping_Nm_s_rad = p.fault_damping_Nm_s_rad;
  return s;
}

kneectl::SensorSample<float> from_c(const kneectl_sample& c) noexcept {
  kneectl::SensorSample<float> s{};
  s.theta_rad = c.theta_rad;
  s.sequence = c.sequence;
  s.has_sequence = c.has_sequence != 0u;
  s.missed_ticks = c.missed_ticks;
  s.emergency_stop = c.emergency_stop != 0u;
  return s;
}

// ---- validation errors in C field paths ------------------------------------------
// The core names fields as the config file does, relative to their section
// ("period_s", "kp"); the C API names the kneectl_params path
// ("scheduler.period_ticks", "motor_pid.kp"). The section is the first one
// whose own validate() gives the very error ControllerConfig::validate() gave
// (validate() checks them in this order); an error no section gives is one of
// ControllerConfig's own checks (section ""). tests/capi/capi_v1_test.c
// checks every field.
constexpr bool same_text(const char* a, const char* b) noexcept {
  if (a == nullptr || b == nullptr) return a == b;
  while (*a != '\0' && *a == *b) {
    ++a;
    ++b;
  }
  return *a == *b;
}

// The C paths of the fields the core validates under their own name: the
// section, a dot, the core's name ("motor_pid.kp"); top-level fields without
// the dot.
constexpr const char* c_paths[] = {
    "rate_hz",
    "fes_pid.output_min",
    "fes_pid.output_max",
    "reference.ramp_s",
    "reference.frequency_hz",
    "motor_pid.kp",
    "motor_pid.ki",
    "motor_pid.kd",
    "motor_pid.output_min",
    "motor_pid.output_max",
    "fes_pid.kp",
    "fes_pid.ki",
    "fes_pid.kd",
    "scheduler.fatigue_threshold",
    "observer.activation_tau_s",
    "observer.fatigue_tau_s",
    "observer.recovery_tau_s",
    "observer.mu_min",
    "stimulator.threshold_current_mA",
    "stimulator.saturation_current_mA",
    "safety.max_current_mA",
    "safety.max_torque_Nm",
    "safety.max_torque_rate_Nm_s",
    "safety.theta_min_rad",
    "safety.theta_max_rad",
    "safety.theta_margin_rad",
    "safety.max_speed_rad_s",
    "safety.max_step_rad",
    "safety.max_repeated_samples",
    "safety.max_missing_samples",
    "safety.max_missed_ticks",
    // ControllerConfig's own cross-checks, named by their full path.
    "reference.target_rad",
    "reference.amplitude_rad",
    "safety.fault_damping_Nm_s_rad",
};

// The fields the core names otherwise (config-file units, or a cross-check
// in ControllerConfig::validate(), section "").
struct Renamed {
  const char* section;
  const char* core;
  const char* c;
};
constexpr Renamed renamed[] = {
    {"reference", "target_deg", "reference.target_rad"},
    {"reference", "slope_deg_s", "reference.slope_rad_s"},
    {"reference", "offset_deg", "reference.offset_rad"},
    {"reference", "amplitude_deg", "reference.amplitude_rad"},
    {"scheduler", "period_s", "scheduler.period_ticks"},
    {"scheduler", "dwell_s", "scheduler.dwell_ticks"},
    {"", "substeps", "observer.substeps"},
    {"", "max_current_mA", "safety.max_current_mA"},
    // hysteresis: kneectl_init() uses the default 0.98 (kneectl_default_options()).
    {"scheduler", "recovery_threshold", "options.recovery_threshold"},
    // A build without the estimator (KNEECTL_FATIGUE_ESTIMATOR=0, the firmware's).
    {"", "fatigue_source", "options.fatigue_source"},
};

// path == section "." core, or == core for section "".
constexpr bool is_path(const char* path, const char* section, const char* core) noexcept {
  if (*section != '\0') {
    while (*section != '\0' && *section == *path) {
      ++section;
      ++path;
    }
    if (*section != '\0' || *path != '.') return false;
    ++path;
  }
  return same_text(path, core);
}

// The core checks "output_min <= 0 and < output_max" (and, for FES, both
// within [0, 1]) under output_min's name; name output_max when it is the culprit.
const char* refine_pid_limit(const char* core, const kneectl::PidConfig<float>& pid, bool fes_range) noexcept {
  const bool min_fine = fes_range ? pid.output_min >= 0.0f : pid.output_min <= 0.0f;  // false for NaN
  return min_fine ? (fes_range ? "fes_pid.output_max" : "output_max") : core;
}

// Runs only on an invalid params, at configuration time: optimised for size.
[[gnu::cold, gnu::noinline]] kneectl::ParamError c_field_path(const kneectl::ParamError& e, const Config& c) noexcept {
  const struct {
    const char* name;
    kneectl::ParamError error;
  } sections[] = {
      {"reference", c.reference.validate()}, {"motor_pid", c.motor_pid.validate()},
      {"fes_pid", c.fes_pid.validate()},     {"scheduler", c.scheduler.validate()},
      {"observer", c.observer.validate()},   {"stimulator", c.stimulator.validate()},
      {"safety", c.safety.validate()},
  };
  const char* section = "";
  for (const auto& s : sections) {
    if (!s.error.ok() && same_text(s.error.field, e.field) && same_text(s.error.expected, e.expected)) {
      section = s.name;
      break;
    }
  }
  const char* core = e.field;
  if (same_text(core, "output_min")) {
    if (same_text(section, "motor_pid")) core = refine_pid_limit(core, c.motor_pid, false);
    if (same_text(section, "fes_pid")) core = refine_pid_limit(core, c.fes_pid, false);
  } else if (same_text(core, "fes_pid.output_min")) {
    core = refine_pid_limit(core, c.fes_pid, true);
  }
  for (const Renamed& r : renamed) {
    if (same_text(r.section, section) && same_text(r.core, core)) return {r.c, e.expected};
  }
  for (const char* path : c_paths) {
    if (is_path(path, section, core)) return {path, e.expected};
  }
  return {section[0] != '\0' ? section : e.field, e.expected};  // not reached while the table is complete
}

// Enumerations and the layout are checked here (C passes plain integers); the
// rest is ControllerConfig::validate(). struct_size is read first: it is the
// only field at the same place in every layout.
constexpr const char* struct_size_expected = "sizeof(kneectl_params) of this library: fill with kneectl_default_params()";

kneectl::ParamError to_config(const kneectl_params& p, Config& c) noexcept {
  if (p.struct_size != sizeof(kneectl_params)) return {"struct_size", struct_size_expected};
  if (p.reference.type > KNEECTL_REFERENCE_SINE) return {"reference.type", "ramp_hold, ramp or sine"};
  if (p.scheduler.type > KNEECTL_SCHEDULER_HYSTERESIS) return {"scheduler.type", "pdt, fes_only, robot_only or hysteresis"};
  if (p.transfer > KNEECTL_TRANSFER_RESET) return {"transfer", "hold or reset"};
  c.rate_hz = p.rate_hz;
  c.reference.type = static_cast<kneectl::ReferenceType>(p.reference.type);
  c.reference.target_rad = p.reference.target_rad;
  c.reference.ramp_s = p.reference.ramp_s;
  c.reference.slope_rad_s = p.reference.slope_rad_s;
  c.reference.offset_rad = p.reference.offset_rad;
  c.reference.amplitude_rad = p.reference.amplitude_rad;
  c.reference.frequency_hz = p.reference.frequency_hz;
  c.motor_pid = from_c(p.motor_pid);
  c.fes_pid = from_c(p.fes_pid);
  c.scheduler.type = static_cast<kneectl::SchedulerType>(p.scheduler.type);
  c.scheduler.dwell_ticks = p.scheduler.dwell_ticks;
  c.scheduler.period_ticks = p.scheduler.period_ticks;
  c.scheduler.fatigue_threshold = p.scheduler.fatigue_threshold;
  c.transfer = static_cast<kneectl::TransferPolicy>(p.transfer);
  c.observer.activation_tau_s = p.observer.activation_tau_s;
  c.observer.fatigue_tau_s = p.observer.fatigue_tau_s;
  c.observer.recovery_tau_s = p.observer.recovery_tau_s;
  c.observer.mu_min = p.observer.mu_min;
  c.observer_substeps = p.observer.substeps;
  c.stimulator.threshold_current_mA = p.stimulator.threshold_current_mA;
  c.stimulator.saturation_current_mA = p.stimulator.saturation_current_mA;
  c.safety = from_c(p.safety);
  const kneectl::ParamError e = c.validate();
  return e.ok() ? e : c_field_path(e, c);
}

kneectl_error error_code(const kneectl::ParamError& e) noexcept {
  if (e.ok()) return KNEECTL_OK;
  return same_text(e.field, "struct_size") ? KNEECTL_ERROR_STRUCT_SIZE : KNEECTL_ERROR_INVALID_PARAMS;
}

bool initialized(const kneectl_controller* ctrl) noexcept { return ctrl->initialized == initialized_magic; }

Controller* controller_of(kneectl_controller* ctrl) noexcept {
  return std::launder(reinterpret_cast<Controller*>(ctrl->storage.bytes));
}

const Controller* controller_of(const kneectl_controller* ctrl) noexcept {
  return std::launder(reinterpret_cast<const Controller*>(ctrl->storage.bytes));
}

void to_c(const kneectl::Command<float>& c, kneectl_command& command) noexcept {
  command.tick = c.tick;
  command.stage = c.stage;
  command.reference_rad = c.reference_rad;
  command.error_rad = c.error_rad;
  command.motor_torque_Nm = c.motor_torque_Nm;
  command.u_fes = c.u_fes;
  command.current_mA = c.current_mA;
  command.fatigue_estimate = c.fatigue_estimate;
  command.mode = static_cast<std::uint32_t>(c.mode);
  command.status = c.status;
  command.fault = static_cast<std::uint32_t>(c.fault);
}

// ---- the latch across re-init and reset (issue 20) --------------------------------
// The fault latched in ctrl, or remembered by it after a failed re-init.
// Storage that never held a controller (initialized not one of the magics)
// has none.
FaultCause held_fault(const kneectl_controller* ctrl) noexcept {
  if (initialized(ctrl)) return controller_of(ctrl)->fault();
  if ((ctrl->initialized & remembered_fault_mask) == remembered_fault_magic) {
    const std::uint32_t code = ctrl->initialized & ~remembered_fault_mask;
    // Only a cause this library latches; anything else (stray memory) is still a fault.
    return code >= 1u && code <= static_cast<std::uint32_t>(FaultCause::stimulator) ? static_cast<FaultCause>(code)
                                                                                    : FaultCause::invalid_call;
  }
  return FaultCause::none;
}

// The stimulator fault a controller in ctrl holds (none when not initialised).
kneectl::StimulatorFault held_stimulator_fault(const kneectl_controller* ctrl) noexcept {
  return initialized(ctrl) ? controller_of(ctrl)->stimulator_fault() : kneectl::StimulatorFault::none;
}

// ctrl is not initialised from here on, but keeps `held` for the next init.
// A failed stimulator with no fault latched is remembered as the stimulator
// fault (0 mA and 0 N·m after the next init): the low byte has no room for
// the degraded mode, and a re-init must not revive the stimulator.
void forget_controller(kneectl_controller* ctrl, FaultCause held, kneectl::StimulatorFault stimulator) noexcept {
  if (held == FaultCause::none && stimulator != kneectl::StimulatorFault::none) held = FaultCause::stimulator;
  ctrl->initialized = held == FaultCause::none ? 0u : remembered_fault_magic | static_cast<std::uint32_t>(held);
}

// Constructs the controller in ctrl; a fault (or a failed stimulator) the
// storage held stays latched.
kneectl_error construct(kneectl_controller* ctrl, const Config& c, FaultCause held,
                        kneectl::StimulatorFault stimulator) noexcept {
  Controller* controller = ::new (static_cast<void*>(ctrl->storage.bytes)) Controller(c);
  if (held != FaultCause::none) controller->latch_fault(held);  // at tick 0
  if (stimulator != kneectl::StimulatorFault::none) controller->report_stimulator_fault(stimulator);
  ctrl->initialized = initialized_magic;
  return KNEECTL_OK;
}

// kneectl_init() and kneectl_init_estimator().
kneectl_error init_controller(kneectl_controller* ctrl, const kneectl_params* params, bool estimator) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  const FaultCause held = held_fault(ctrl);
  const kneectl::StimulatorFault stimulator = held_stimulator_fault(ctrl);
  forget_controller(ctrl, held, stimulator);
  if (params == nullptr) return KNEECTL_ERROR_NULL;
  Config c{};
  c.estimator.enabled = estimator;  // validated with the rest; its defaults are valid
  const kneectl::ParamError e = to_config(*params, c);
  if (!e.ok()) return error_code(e);
  if (estimator) c.model.muscle.dynamics = c.observer;  // the C API's one muscle model
  return construct(ctrl, c, held, stimulator);
}

// What an error return writes into the caller's command: the safe state,
// 0 mA and 0 N·m, with the latched cause (or invalid_call when none is).
void write_safe_command(const kneectl_controller* ctrl, kneectl_command* command) noexcept {
  if (command == nullptr) return;
  FaultCause cause = ctrl != nullptr ? held_fault(ctrl) : FaultCause::none;
  if (cause == FaultCause::none) cause = FaultCause::invalid_call;
  *command = kneectl_command{};
  command->tick = ctrl != nullptr && initialized(ctrl) ? controller_of(ctrl)->state().tick : 0u;
  command->fatigue_estimate = ctrl != nullptr && initialized(ctrl) ? controller_of(ctrl)->fatigue_estimate() : 0.0f;
  command->status = KNEECTL_STATUS_FAULT;
  command->fault = static_cast<std::uint32_t>(cause);
}

// ---- kneectl_options --------------------------------------------------------------
// The option fields the core validates, under their C path. Each sub-config
// is validated on its own so the error names the options field; a cross-check
// only ControllerConfig::validate() makes keeps its params path.
struct OptionPath {
  const char* core;
  const char* c;
};
constexpr OptionPath motor_pid_paths[] = {
    {"tracking_time_constant_s", "options.motor_pid.tracking_time_constant_s"},
    {"integral_min", "options.motor_pid.integral_min"},
    {"integral_max", "options.motor_pid.integral_max"},
    {"derivative_filter_tau_s", "options.motor_pid.derivative_filter_tau_s"},
};
constexpr OptionPath fes_pid_paths[] = {
    {"tracking_time_constant_s", "options.fes_pid.tracking_time_constant_s"},
    {"integral_min", "options.fes_pid.integral_min"},
    {"integral_max", "options.fes_pid.integral_max"},
    {"derivative_filter_tau_s", "options.fes_pid.derivative_filter_tau_s"},
};
constexpr OptionPath model_paths[] = {
    {"mass_kg", "options.model.mass_kg"},     {"com_distance_m", "options.model.com_distance_m"},
    {"inertia_kgm2", "options.model.inertia_kgm2"}, {"gravity_mps2", "options.model.gravity_mps2"},
    {"theta_eq_rad", "options.model.theta_eq_rad"}, {"phi0_rad", "options.model.phi0_rad"},
    {"d1", "options.model.d1"}, {"d2", "options.model.d2"}, {"d3", "options.model.d3"},
    {"d4", "options.model.d4"}, {"d5", "options.model.d5"}, {"d6", "options.model.d6"},
    {"c0", "options.model.c0"}, {"c1", "options.model.c1"}, {"c2", "options.model.c2"},
    {"c3", "options.model.c3"},
};

template <std::size_t N>
kneectl::ParamError option_path(const kneectl::ParamError& e, const OptionPath (&paths)[N]) noexcept {
  for (const OptionPath& p : paths)
    if (same_text(p.core, e.field)) return {p.c, e.expected};
  return e;  // a params field (e.g. a gain), already named by to_config()
}

kneectl::PidConfig<float> with_options(kneectl::PidConfig<float> pid, const kneectl_pid_options& o) noexcept {
  pid.anti_windup = static_cast<kneectl::AntiWindup>(o.anti_windup);
  pid.derivative_on = static_cast<kneectl::DerivativeOn>(o.derivative_on);
  pid.tracking_time_constant_s = o.tracking_time_constant_s;
  pid.integral_min = o.integral_min;
  pid.integral_max = o.integral_max;
  pid.derivative_filter_tau_s = o.derivative_filter_tau_s;
  return pid;
}

kneectl_pid_options to_c_options(const kneectl::PidConfig<float>& pid) noexcept {
  return {static_cast<std::uint32_t>(pid.anti_windup), pid.tracking_time_constant_s, pid.integral_min,
          pid.integral_max,  pid.derivative_filter_tau_s,  static_cast<std::uint32_t>(pid.derivative_on)};
}

constexpr const char* options_size_expected = "sizeof(kneectl_options) of this library: fill with kneectl_default_options()";

// params through to_config(), then the options on top; the same checks as
// kneectl_init() plus the options'.
kneectl::ParamError to_config(const kneectl_params& p, const kneectl_options& o, Config& c) noexcept {
  if (o.struct_size != sizeof(kneectl_options)) return {"options.struct_size", options_size_expected};
  if (o.motor_pid.anti_windup > KNEECTL_ANTI_WINDUP_BACK_CALCULATION)
    return {"options.motor_pid.anti_windup", "none, conditional_integration or back_calculation"};
  if (o.fes_pid.anti_windup > KNEECTL_ANTI_WINDUP_BACK_CALCULATION)
    return {"options.fes_pid.anti_windup", "none, conditional_integration or back_calculation"};
  if (o.motor_pid.derivative_on > KNEECTL_DERIVATIVE_ON_MEASUREMENT)
    return {"options.motor_pid.derivative_on", "error or measurement"};
  if (o.fes_pid.derivative_on > KNEECTL_DERIVATIVE_ON_MEASUREMENT)
    return {"options.fes_pid.derivative_on", "error or measurement"};
  if (o.handover_type > KNEECTL_HANDOVER_BLEND) return {"options.handover_type", "instant or blend"};
  if (o.fatigue_source > KNEECTL_FATIGUE_SOURCE_ESTIMATOR) return {"options.fatigue_source", "observer or estimator"};
  // Set before to_config() validates, so a hysteresis threshold pair is
  // judged with the caller's recovery_threshold (named through `renamed`).
  c.scheduler.recovery_threshold = o.recovery_threshold;
  if (kneectl::ParamError e = to_config(p, c); !e.ok()) return e;
  c.motor_pid = with_options(c.motor_pid, o.motor_pid);
  c.fes_pid = with_options(c.fes_pid, o.fes_pid);
  if (kneectl::ParamError e = c.motor_pid.validate(); !e.ok()) return option_path(e, motor_pid_paths);
  if (kneectl::ParamError e = c.fes_pid.validate(); !e.ok()) return option_path(e, fes_pid_paths);
  c.handover.type = static_cast<kneectl::HandoverType>(o.handover_type);
  c.handover.feedforward = o.feedforward != 0u;
  c.handover.preactivate_s = o.preactivate_s;
  c.handover.fade_s = o.fade_s;
  if (!(o.preactivate_s >= 0.0f && o.preactivate_s <= 60.0f)) return {"options.preactivate_s", "a number in [0, 60] s"};
  if (!(o.fade_s >= 0.0f && o.fade_s <= 60.0f)) return {"options.fade_s", "a number in [0, 60] s"};
  const kneectl_model_params& m = o.model;
  c.model.shank = {m.mass_kg, m.com_distance_m, m.inertia_kgm2, m.gravity_mps2, m.theta_eq_rad};
  c.model.passive = {m.phi0_rad, m.d1, m.d2, m.d3, m.d4, m.d5, m.d6};
  c.model.muscle.c0 = m.c0;
  c.model.muscle.c1 = m.c1;
  c.model.muscle.c2 = m.c2;
  c.model.muscle.c3 = m.c3;
  c.model.muscle.dynamics = c.observer;  // the C API's one muscle model
  // The core leaves the model unchecked (flash); a C caller gets it checked.
  if (kneectl::ParamError e = c.model.shank.validate(); !e.ok()) return option_path(e, model_paths);
  if (kneectl::ParamError e = c.model.passive.validate(); !e.ok()) return option_path(e, model_paths);
  if (kneectl::ParamError e = c.model.muscle.validate(); !e.ok()) return option_path(e, model_paths);
  c.estimator.enabled = o.fatigue_source == KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
  const kneectl::ParamError e = c.validate();
  return e.ok() ? e : c_field_path(e, c);
}

}  // namespace

extern "C" {

void kneectl_default_options(kneectl_options* options) {
  if (options == nullptr) return;
  const Config c{};
  kneectl_options& o = *options;
  o = kneectl_options{};
  o.struct_size = sizeof(kneectl_options);
  o.recovery_threshold = c.scheduler.recovery_threshold;
  o.motor_pid = to_c_options(c.motor_pid);
  o.fes_pid = to_c_options(c.fes_pid);
  o.handover_type = static_cast<std::uint32_t>(c.handover.type);
  o.feedforward = c.handover.feedforward ? 1u : 0u;
  o.preactivate_s = c.handover.preactivate_s;
  o.fade_s = c.handover.fade_s;
  o.fatigue_source = c.estimator.enabled ? KNEECTL_FATIGUE_SOURCE_ESTIMATOR : KNEECTL_FATIGUE_SOURCE_OBSERVER;
  const kneectl::PlantParams<float>& m = c.model;
  o.model = {m.shank.mass_kg,   m.shank.com_distance_m, m.shank.inertia_kgm2, m.shank.gravity_mps2,
             m.shank.theta_eq_rad, m.passive.phi0_rad, m.passive.d1,       m.passive.d2,
             m.passive.d3,      m.passive.d4,          m.passive.d5,        m.passive.d6,
             m.muscle.c0,       m.muscle.c1,           m.muscle.c2,         m.muscle.c3};
}

kneectl_error kneectl_validate_options(const kneectl_params* params, const kneectl_options* options,
                                       const char** field, const char** expected) {
  if (params == nullptr || options == nullptr) return KNEECTL_ERROR_NULL;
  Config c{};
  const kneectl::ParamError e = to_config(*params, *options, c);
  if (e.ok()) return KNEECTL_OK;
  if (field != nullptr) *field = e.field;
  if (expected != nullptr) *expected = e.expected;
  return same_text(e.field, "options.struct_size") ? KNEECTL_ERROR_STRUCT_SIZE : error_code(e);
}

kneectl_error kneectl_init_with_options(kneectl_controller* ctrl, const kneectl_params* params,
                                        const kneectl_options* options) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  const FaultCause held = held_fault(ctrl);
  const kneectl::StimulatorFault stimulator = held_stimulator_fault(ctrl);
  forget_controller(ctrl, held, stimulator);
  if (params == nullptr || options == nullptr) return KNEECTL_ERROR_NULL;
  Config c{};
  const kneectl::ParamError e = to_config(*params, *options, c);
  if (!e.ok()) return same_text(e.field, "options.struct_size") ? KNEECTL_ERROR_STRUCT_SIZE : error_code(e);
  return construct(ctrl, c, held, stimulator);
}

uint32_t kneectl_api_version(void) { return KNEECTL_API_VERSION; }

void kneectl_default_params(kneectl_params* params) {
  if (params == nullptr) return;
  const Config c{};
  kneectl_params& p = *params;
  p = kneectl_params{};
  p.struct_size = sizeof(kneectl_params);
  p.rate_hz = c.rate_hz;
  p.reference.type = static_cast<std::uint32_t>(c.reference.type);
  p.reference.target_rad = c.reference.target_rad;
  p.reference.ramp_s = c.reference.ramp_s;
  p.reference.slope_rad_s = c.reference.slope_rad_s;
  p.reference.offset_rad = c.reference.offset_rad;
  p.reference.amplitude_rad = c.reference.amplitude_rad;
  p.reference.frequency_hz = c.reference.frequency_hz;
  p.motor_pid = to_c(c.motor_pid);
  p.fes_pid = to_c(c.fes_pid);
  p.transfer = static_cast<std::uint32_t>(c.transfer);
  p.scheduler.type = static_cast<std::uint32_t>(c.scheduler.type);
  p.scheduler.fatigue_threshold = c.scheduler.fatigue_threshold;
  p.scheduler.dwell_ticks = c.scheduler.dwell_ticks;
  p.scheduler.period_ticks = c.scheduler.period_ticks;
  p.observer.activation_tau_s = c.observer.activation_tau_s;
  p.observer.fatigue_tau_s = c.observer.fatigue_tau_s;
  p.observer.recovery_tau_s = c.observer.recovery_tau_s;
  p.observer.mu_min = c.observer.mu_min;
  p.observer.substeps = c.observer_substeps;
  p.stimulator.threshold_current_mA = c.stimulator.threshold_current_mA;
  p.stimulator.saturation_current_mA = c.stimulator.saturation_current_mA;
  p.safety = to_c(c.safety);
}

kneectl_error kneectl_validate_params(const kneectl_params* params, const char** field, const char** expected) {
  if (params == nullptr) return KNEECTL_ERROR_NULL;
  Config c{};
  const kneectl::ParamError e = to_config(*params, c);
  if (e.ok()) return KNEECTL_OK;
  if (field != nullptr) *field = e.field;
  if (expected != nullptr) *expected = e.expected;
  return error_code(e);
}

kneectl_error kneectl_init(kneectl_controller* ctrl, const kneectl_params* params) {
  return init_controller(ctrl, params, false);
}

kneectl_error kneectl_init_estimator(kneectl_controller* ctrl, const kneectl_params* params) {
  return init_controller(ctrl, params, true);
}

kneectl_error kneectl_fatigue_std(const kneectl_controller* ctrl, float* std_dev) {
  if (ctrl == nullptr || std_dev == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  *std_dev = controller_of(ctrl)->fatigue_std();
  return KNEECTL_OK;
}

kneectl_error kneectl_reset(kneectl_controller* ctrl) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  controller_of(ctrl)->reset();  // keeps a latched fault
  return KNEECTL_OK;
}

kneectl_error kneectl_power_on_reset(kneectl_controller* ctrl) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) {
    forget_controller(ctrl, FaultCause::none, kneectl::StimulatorFault::none);
    return KNEECTL_OK;
  }
  controller_of(ctrl)->power_on_reset();
  return KNEECTL_OK;
}

kneectl_error kneectl_tick_sample(kneectl_controller* ctrl, const kneectl_sample* sample, kneectl_command* command) {
  if (ctrl == nullptr || command == nullptr) {
    write_safe_command(ctrl, command);
    return KNEECTL_ERROR_NULL;
  }
  if (!initialized(ctrl)) {
    write_safe_command(ctrl, command);
    return KNEECTL_ERROR_NOT_INITIALIZED;
  }
  if (sample == nullptr) {
    // No sample is no measurement: the controller latches, as it would on a NaN.
    controller_of(ctrl)->latch_fault(FaultCause::invalid_call);
    write_safe_command(ctrl, command);
    return KNEECTL_ERROR_NULL;
  }
  to_c(controller_of(ctrl)->tick(from_c(*sample)), *command);
  return KNEECTL_OK;
}

kneectl_error kneectl_tick(kneectl_controller* ctrl, float theta_rad, kneectl_command* command) {
  if (ctrl == nullptr || command == nullptr) {
    write_safe_command(ctrl, command);
    return KNEECTL_ERROR_NULL;
  }
  if (!initialized(ctrl)) {
    write_safe_command(ctrl, command);
    return KNEECTL_ERROR_NOT_INITIALIZED;
  }
  to_c(controller_of(ctrl)->tick(theta_rad), *command);
  return KNEECTL_OK;
}

kneectl_error kneectl_fault(const kneectl_controller* ctrl, uint32_t* cause, uint64_t* tick) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  const kneectl::SafetyState<float>& s = controller_of(ctrl)->state().safety;
  if (cause != nullptr) *cause = static_cast<std::uint32_t>(s.fault);
  if (tick != nullptr) *tick = s.faulted() ? s.fault_tick : 0u;
  return KNEECTL_OK;
}

kneectl_error kneectl_emergency_stop(kneectl_controller* ctrl) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  controller_of(ctrl)->emergency_stop();
  return KNEECTL_OK;
}

kneectl_error kneectl_clear_fault(kneectl_controller* ctrl, const kneectl_sample* sample, uint32_t* blocking_cause) {
  if (ctrl == nullptr || sample == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  const FaultCause blocked = controller_of(ctrl)->clear_fault(from_c(*sample));
  if (blocking_cause != nullptr) *blocking_cause = static_cast<std::uint32_t>(blocked);
  return blocked == FaultCause::none ? KNEECTL_OK : KNEECTL_ERROR_CLEAR_REFUSED;
}

kneectl_error kneectl_fatigue_estimate(const kneectl_controller* ctrl, float* mu) {
  if (ctrl == nullptr || mu == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  *mu = controller_of(ctrl)->fatigue_estimate();
  return KNEECTL_OK;
}

kneectl_error kneectl_seed_fatigue_estimate(kneectl_controller* ctrl, float mu, float activation) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  return controller_of(ctrl)->seed_fatigue_estimate(mu, activation) ? KNEECTL_OK : KNEECTL_ERROR_OUT_OF_RANGE;
}

kneectl_error kneectl_stimulation_of(const kneectl_controller* ctrl, const kneectl_command* command,
                                     kneectl_stimulation* pulse) {
  if (ctrl == nullptr || command == nullptr || pulse == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  const kneectl::BiphasicPulse<float> p = controller_of(ctrl)->config().stimulation.pulse(command->current_mA);
  pulse->channel = p.channel;
  pulse->ramp_pulses = p.ramp_pulses;
  pulse->current_mA = p.current_mA;
  pulse->pulse_width_us = p.pulse_width_us;
  pulse->interphase_us = p.interphase_us;
  pulse->period_ms = p.period_ms;
  return KNEECTL_OK;
}

kneectl_error kneectl_report_stimulator_fault(kneectl_controller* ctrl, uint32_t cause) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  if (cause < KNEECTL_STIM_FAULT_ELECTRODE_ERROR || cause > KNEECTL_STIM_FAULT_DEVICE_ERROR)
    return KNEECTL_ERROR_OUT_OF_RANGE;
  controller_of(ctrl)->report_stimulator_fault(static_cast<kneectl::StimulatorFault>(cause));
  return KNEECTL_OK;
}

kneectl_error kneectl_stimulator_fault(const kneectl_controller* ctrl, uint32_t* cause) {
  if (ctrl == nullptr || cause == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  *cause = static_cast<std::uint32_t>(controller_of(ctrl)->stimulator_fault());
  return KNEECTL_OK;
}

kneectl_error kneectl_clear_stimulator_fault(kneectl_controller* ctrl) {
  if (ctrl == nullptr) return KNEECTL_ERROR_NULL;
  if (!initialized(ctrl)) return KNEECTL_ERROR_NOT_INITIALIZED;
  controller_of(ctrl)->clear_stimulator_fault();
  return KNEECTL_OK;
}

}  // extern "C"
