// The C API of include/kneectl/kneectl.h over HybridController<float>. The
// same file is compiled for the host (library kneectl_c) and for the firmware
// (firmware/CMakeLists.txt). Field-by-field copies only: kneectl_default_params
// reads ControllerConfig<float>{} so the paper's values and the safety
// defaults live in one place.
#include "kneectl/kneectl.h"

#include <cstddef>
#include <new>
#include <type_traits>

#include "kneectl/controller.hpp"
#include "kneectl/kneectl_fields.hpp"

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
// a version bump. History: 1024 B until issue 15's estimator and issue 13's
// table reference took HybridController<float> to 1000 B; issue 22's
// stimulation config and limits to 1048 B, and the storage to 1280 B (API
// version 2). Issue 19 gives the host 4096 B (API version 3), so the next
// features grow inside it; a firmware build defines
// KNEECTL_CONTROLLER_STORAGE_BYTES to what its configuration needs, checked here.
static_assert(sizeof(Controller) <= KNEECTL_CONTROLLER_STORAGE_BYTES,
              "KNEECTL_CONTROLLER_STORAGE_BYTES too small for HybridController<float> in this configuration");
static_assert(alignof(Controller) <= alignof(decltype(kneectl_controller::storage)),
              "kneectl_controller storage under-aligned for HybridController<float>");
static_assert(std::is_trivially_destructible_v<Controller>, "storage is reused without a destructor call");
// The run state a controller carries between ticks (what must survive in RAM):
// 128 B before the fatigue estimator, whose estimate and covariance add 124 B;
// its disturbance state (issue 24: d, its variance, its covariance with z) 28 B.
static_assert(sizeof(kneectl::ControllerState<float>) <= 288, "controller run state grew");

// ---- layout (ABI) -------------------------------------------------------------
// Every struct's size, identical on the targets (AAPCS Cortex-M, x86-64,
// AArch64: uint64_t 8-aligned), asserted here for every compiler that builds
// the library, the firmware's included; the structs have no interior padding.
// Every field's offset is generated from the field lists and held to
// tests/data/capi_abi_layout.txt by the ctest capi_abi_layout. A change to
// either is an ABI change: append fields only and bump KNEECTL_API_VERSION.
static_assert(KNEECTL_API_VERSION == 4u,
              "layout below is API version 4 (v1; storage 1280 B in v2, 4096 B in v3; options.estimator in v4)");
static_assert(sizeof(kneectl_reference_params) == 28);
static_assert(sizeof(kneectl_pid_params) == 20);
static_assert(sizeof(kneectl_scheduler_params) == 24);
static_assert(sizeof(kneectl_observer_params) == 20);
static_assert(sizeof(kneectl_stimulator_params) == 8);
static_assert(sizeof(kneectl_safety_params) == 52);
static_assert(sizeof(kneectl_params) == 184);  // 184 B of fields (180 B + tail padding to 8 before issue 19)
static_assert(sizeof(kneectl_sample) == 20);
static_assert(sizeof(kneectl_command) == 56);  // 52 B of fields + tail padding to 8
static_assert(sizeof(kneectl_pid_options) == 24);
static_assert(sizeof(kneectl_model_params) == 64);
static_assert(sizeof(kneectl_estimator_options) == 32);
static_assert(sizeof(kneectl_options) == 172);  // 140 B in v3, before the estimator's options
static_assert(sizeof(kneectl_controller) == KNEECTL_CONTROLLER_STORAGE_BYTES + 8);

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
// The params and options fields: kneectl_fields.hpp's lists, both ways.
using kneectl::c_fields::c_path;

using kneectl::c_fields::from_c;  // kneectl_sample
using kneectl::c_fields::to_c;    // kneectl_command

// ---- validation ---------------------------------------------------------------------
// ControllerConfig::validate() names the member and its section
// (ParamError::in); c_path() turns that into the C path. Enumerations are
// checked here where C passes plain integers the core's types cannot hold;
// the rest is the core's. struct_size is read first: it is the only field at
// the same place in every layout.
constexpr const char* struct_size_field = "struct_size";
constexpr const char* options_struct_size_field = "options.struct_size";
constexpr const char* struct_size_expected = "sizeof(kneectl_params) of this library: fill with kneectl_default_params()";

// Runs only on an invalid config, at configuration time: kept out of line.
[[gnu::cold, gnu::noinline]] kneectl::ParamError named(const kneectl::ParamError& e) noexcept {
  return {c_path(e), e.expected};
}
[[gnu::cold, gnu::noinline]] kneectl::ParamError named_option(const kneectl::ParamError& e) noexcept {
  return {kneectl::c_fields::c_option_path(e), e.expected};
}

// params into c: the checks of what C passes as plain integers, then the fields.
kneectl::ParamError read_params(const kneectl_params& p, Config& c) noexcept {
  if (p.struct_size != sizeof(kneectl_params)) return {struct_size_field, struct_size_expected};
  if (p.reference.type > KNEECTL_REFERENCE_SINE) return {"reference.type", "ramp_hold, ramp or sine"};
  if (p.scheduler.type > KNEECTL_SCHEDULER_HYSTERESIS) return {"scheduler.type", "pdt, fes_only, robot_only or hysteresis"};
  if (p.transfer > KNEECTL_TRANSFER_RESET) return {"transfer", "hold or reset"};
  kneectl::c_fields::from_c(p, c);
  return {};
}

kneectl::ParamError to_config(const kneectl_params& p, Config& c) noexcept {
  if (kneectl::ParamError e = read_params(p, c); !e.ok()) return e;
  const kneectl::ParamError e = c.validate();
  return e.ok() ? e : named(e);
}

kneectl_error error_code(const kneectl::ParamError& e) noexcept {
  if (e.ok()) return KNEECTL_OK;
  return e.field == struct_size_field || e.field == options_struct_size_field ? KNEECTL_ERROR_STRUCT_SIZE
                                                                             : KNEECTL_ERROR_INVALID_PARAMS;
}

bool initialized(const kneectl_controller* ctrl) noexcept { return ctrl->initialized == initialized_magic; }

Controller* controller_of(kneectl_controller* ctrl) noexcept {
  return std::launder(reinterpret_cast<Controller*>(ctrl->storage.bytes));
}

const Controller* controller_of(const kneectl_controller* ctrl) noexcept {
  return std::launder(reinterpret_cast<const Controller*>(ctrl->storage.bytes));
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

// What every call on a controller checks first, in this order: a null
// argument is KNEECTL_ERROR_NULL, storage without a controller
// KNEECTL_ERROR_NOT_INITIALIZED.
kneectl_error check_call(const kneectl_controller* ctrl, bool arguments_present) noexcept {
  if (ctrl == nullptr || !arguments_present) return KNEECTL_ERROR_NULL;
  return initialized(ctrl) ? KNEECTL_OK : KNEECTL_ERROR_NOT_INITIALIZED;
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
constexpr const char* options_size_expected = "sizeof(kneectl_options) of this library: fill with kneectl_default_options()";

// params and options into c, checked as kneectl_init() checks params, plus
// the model (which the core checks only for the estimator: flash).
kneectl::ParamError to_config(const kneectl_params& p, const kneectl_options& o, Config& c) noexcept {
  if (o.struct_size != sizeof(kneectl_options)) return {options_struct_size_field, options_size_expected};
  if (o.fatigue_source > KNEECTL_FATIGUE_SOURCE_ESTIMATOR) return {"options.fatigue_source", "observer or estimator"};
  // Before to_config() validates: a hysteresis threshold pair is judged with
  // the caller's recovery_threshold, the PID options with its gains.
  if (kneectl::ParamError e = read_params(p, c); !e.ok()) return e;
  kneectl::c_fields::from_c(o, c);
  c.model.muscle.dynamics = c.observer;  // the C API's one muscle model
  if (kneectl::ParamError e = c.validate(); !e.ok()) return named_option(e);
  if (kneectl::ParamError e = c.model.shank.validate(); !e.ok()) return named_option(e.in("model.shank"));
  if (kneectl::ParamError e = c.model.passive.validate(); !e.ok()) return named_option(e.in("model.passive"));
  if (kneectl::ParamError e = c.model.muscle.validate(); !e.ok()) return named_option(e.in("model.muscle"));
  return {};
}

}  // namespace


extern "C" {

void kneectl_default_options(kneectl_options* options) {
  if (options == nullptr) return;
  *options = kneectl_options{};
  options->struct_size = sizeof(kneectl_options);
  kneectl::c_fields::to_c(Config{}, *options);
}

kneectl_error kneectl_validate_options(const kneectl_params* params, const kneectl_options* options,
                                       const char** field, const char** expected) {
  if (params == nullptr || options == nullptr) return KNEECTL_ERROR_NULL;
  Config c{};
  const kneectl::ParamError e = to_config(*params, *options, c);
  if (e.ok()) return KNEECTL_OK;
  if (field != nullptr) *field = e.field;
  if (expected != nullptr) *expected = e.expected;
  return error_code(e);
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
  if (!e.ok()) return error_code(e);
  return construct(ctrl, c, held, stimulator);
}

uint32_t kneectl_api_version(void) { return KNEECTL_API_VERSION; }

void kneectl_default_params(kneectl_params* params) {
  if (params == nullptr) return;
  *params = kneectl_params{};
  params->struct_size = sizeof(kneectl_params);
  kneectl::c_fields::to_c(Config{}, *params);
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
  if (const kneectl_error e = check_call(ctrl, std_dev != nullptr); e != KNEECTL_OK) return e;
  *std_dev = controller_of(ctrl)->fatigue_std();
  return KNEECTL_OK;
}

kneectl_error kneectl_reset(kneectl_controller* ctrl) {
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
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
  kneectl_error e = check_call(ctrl, command != nullptr);
  if (e == KNEECTL_OK && sample == nullptr) {
    // No sample is no measurement: the controller latches, as it would on a NaN.
    controller_of(ctrl)->latch_fault(FaultCause::invalid_call);
    e = KNEECTL_ERROR_NULL;
  }
  if (e != KNEECTL_OK) {
    write_safe_command(ctrl, command);
    return e;
  }
  to_c(controller_of(ctrl)->tick(from_c(*sample)), *command);
  return KNEECTL_OK;
}

kneectl_error kneectl_tick(kneectl_controller* ctrl, float theta_rad, kneectl_command* command) {
  if (const kneectl_error e = check_call(ctrl, command != nullptr); e != KNEECTL_OK) {
    write_safe_command(ctrl, command);
    return e;
  }
  to_c(controller_of(ctrl)->tick(theta_rad), *command);
  return KNEECTL_OK;
}

kneectl_error kneectl_fault(const kneectl_controller* ctrl, uint32_t* cause, uint64_t* tick) {
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
  const kneectl::SafetyState<float>& s = controller_of(ctrl)->state().safety;
  if (cause != nullptr) *cause = static_cast<std::uint32_t>(s.fault);
  if (tick != nullptr) *tick = s.faulted() ? s.fault_tick : 0u;
  return KNEECTL_OK;
}

kneectl_error kneectl_emergency_stop(kneectl_controller* ctrl) {
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
  controller_of(ctrl)->emergency_stop();
  return KNEECTL_OK;
}

kneectl_error kneectl_clear_fault(kneectl_controller* ctrl, const kneectl_sample* sample, uint32_t* blocking_cause) {
  if (const kneectl_error e = check_call(ctrl, sample != nullptr); e != KNEECTL_OK) return e;
  const FaultCause blocked = controller_of(ctrl)->clear_fault(from_c(*sample));
  if (blocking_cause != nullptr) *blocking_cause = static_cast<std::uint32_t>(blocked);
  return blocked == FaultCause::none ? KNEECTL_OK : KNEECTL_ERROR_CLEAR_REFUSED;
}

kneectl_error kneectl_fatigue_estimate(const kneectl_controller* ctrl, float* mu) {
  if (const kneectl_error e = check_call(ctrl, mu != nullptr); e != KNEECTL_OK) return e;
  *mu = controller_of(ctrl)->fatigue_estimate();
  return KNEECTL_OK;
}

kneectl_error kneectl_seed_fatigue_estimate(kneectl_controller* ctrl, float mu, float activation) {
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
  return controller_of(ctrl)->seed_fatigue_estimate(mu, activation) ? KNEECTL_OK : KNEECTL_ERROR_OUT_OF_RANGE;
}

kneectl_error kneectl_stimulation_of(const kneectl_controller* ctrl, const kneectl_command* command,
                                     kneectl_stimulation* pulse) {
  if (const kneectl_error e = check_call(ctrl, command != nullptr && pulse != nullptr); e != KNEECTL_OK) return e;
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
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
  if (cause < KNEECTL_STIM_FAULT_ELECTRODE_ERROR || cause > KNEECTL_STIM_FAULT_DEVICE_ERROR)
    return KNEECTL_ERROR_OUT_OF_RANGE;
  controller_of(ctrl)->report_stimulator_fault(static_cast<kneectl::StimulatorFault>(cause));
  return KNEECTL_OK;
}

kneectl_error kneectl_stimulator_fault(const kneectl_controller* ctrl, uint32_t* cause) {
  if (const kneectl_error e = check_call(ctrl, cause != nullptr); e != KNEECTL_OK) return e;
  *cause = static_cast<std::uint32_t>(controller_of(ctrl)->stimulator_fault());
  return KNEECTL_OK;
}

kneectl_error kneectl_clear_stimulator_fault(kneectl_controller* ctrl) {
  if (const kneectl_error e = check_call(ctrl, true); e != KNEECTL_OK) return e;
  controller_of(ctrl)->clear_stimulator_fault();
  return KNEECTL_OK;
}

}  // extern "C"
