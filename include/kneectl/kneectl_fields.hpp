// kneectl_params / kneectl_options <-> ControllerConfig, one line per field.
// The lists below drive the conversions both ways (the C API, the
// parameter-block export, the firmware probe) and the C field paths in
// validation errors, so a field added to a C struct is added here once and
// nowhere else is hand-mapped. The safety fields are kneectl.h's own list
// (KNEECTL_SAFETY_PARAMS_FIELDS), which also declares their C struct.
//
// X(c, cpp): `c` is the path below kneectl_params (kneectl_options), `cpp`
// the ControllerConfig member it maps to. The error names line up with no
// table of exceptions because each validate() names its member and
// ControllerConfig::validate() adds the section (ParamError::in):
//  - params: ParamError's member path is the C path (motor_pid.kp, observer.substeps);
//  - options: the member path is `cpp` (handover.preactivate_s -> options.preactivate_s).
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "kneectl/controller.hpp"
#include "kneectl/kneectl.h"

// One loop's kneectl_pid_params (the C side names the gains flat).
#define KNEECTL_PID_PARAMS_FIELDS(X, loop)  \
  X(loop.kp, loop.gains.kp)                 \
  X(loop.ki, loop.gains.ki)                 \
  X(loop.kd, loop.gains.kd)                 \
  X(loop.output_min, loop.output_min)       \
  X(loop.output_max, loop.output_max)

#define KNEECTL_PARAMS_FIELDS(X)                                      \
  X(rate_hz, rate_hz)                                                 \
  X(reference.type, reference.type)                                   \
  X(reference.target_rad, reference.target_rad)                       \
  X(reference.ramp_s, reference.ramp_s)                               \
  X(reference.slope_rad_s, reference.slope_rad_s)                     \
  X(reference.offset_rad, reference.offset_rad)                       \
  X(reference.amplitude_rad, reference.amplitude_rad)                 \
  X(reference.frequency_hz, reference.frequency_hz)                   \
  KNEECTL_PID_PARAMS_FIELDS(X, motor_pid)                            \
  KNEECTL_PID_PARAMS_FIELDS(X, fes_pid)                              \
  X(transfer, transfer)                                               \
  X(scheduler.type, scheduler.type)                                   \
  X(scheduler.fatigue_threshold, scheduler.fatigue_threshold)         \
  X(scheduler.dwell_ticks, scheduler.dwell_ticks)                     \
  X(scheduler.period_ticks, scheduler.period_ticks)                   \
  X(observer.activation_tau_s, observer.activation_tau_s)             \
  X(observer.fatigue_tau_s, observer.fatigue_tau_s)                   \
  X(observer.recovery_tau_s, observer.recovery_tau_s)                 \
  X(observer.mu_min, observer.mu_min)                                 \
  X(observer.substeps, observer_substeps)                             \
  X(stimulator.threshold_current_mA, stimulator.threshold_current_mA) \
  X(stimulator.saturation_current_mA, stimulator.saturation_current_mA)

// kneectl.h's KNEECTL_PID_OPTIONS_FIELDS, as X(c, cpp) lines for one loop.
#define KNEECTL_MOTOR_PID_OPTION(type, name) KNEECTL_OPTION_X(motor_pid.name, motor_pid.name)
#define KNEECTL_FES_PID_OPTION(type, name) KNEECTL_OPTION_X(fes_pid.name, fes_pid.name)
// kneectl.h's KNEECTL_ESTIMATOR_OPTIONS_FIELDS, as X(c, cpp) lines.
#define KNEECTL_ESTIMATOR_OPTION(type, name) KNEECTL_OPTION_X(estimator.name, estimator.name)

// KNEECTL_OPTION_X is the X of the expansion (a macro cannot pass X on
// through kneectl.h's one-argument list).
#define KNEECTL_OPTIONS_FIELDS(X)                         \
  X(recovery_threshold, scheduler.recovery_threshold)     \
  KNEECTL_PID_OPTIONS_FIELDS(KNEECTL_MOTOR_PID_OPTION)    \
  KNEECTL_PID_OPTIONS_FIELDS(KNEECTL_FES_PID_OPTION)      \
  X(handover_type, handover.type)                         \
  X(feedforward, handover.feedforward)                    \
  X(preactivate_s, handover.preactivate_s)                \
  X(fade_s, handover.fade_s)                              \
  X(fatigue_source, estimator.enabled)                    \
  X(model.mass_kg, model.shank.mass_kg)                   \
  X(model.com_distance_m, model.shank.com_distance_m)     \
  X(model.inertia_kgm2, model.shank.inertia_kgm2)         \
  X(model.gravity_mps2, model.shank.gravity_mps2)         \
  X(model.theta_eq_rad, model.shank.theta_eq_rad)         \
  X(model.phi0_rad, model.passive.phi0_rad)               \
  X(model.d1, model.passive.d1)                           \
  X(model.d2, model.passive.d2)                           \
  X(model.d3, model.passive.d3)                           \
  X(model.d4, model.passive.d4)                           \
  X(model.d5, model.passive.d5)                           \
  X(model.d6, model.passive.d6)                           \
  X(model.c0, model.muscle.c0)                            \
  X(model.c1, model.muscle.c1)                            \
  X(model.c2, model.muscle.c2)                            \
  X(model.c3, model.muscle.c3)                            \
  KNEECTL_ESTIMATOR_OPTIONS_FIELDS(KNEECTL_ESTIMATOR_OPTION)

// kneectl_sample -> SensorSample<float> and Command<float> -> kneectl_command:
// X(name), the same member name on both sides.
#define KNEECTL_SAMPLE_FIELDS(X) X(theta_rad) X(sequence) X(has_sequence) X(missed_ticks) X(emergency_stop)
#define KNEECTL_COMMAND_FIELDS(X)                                                                        \
  X(tick) X(stage) X(reference_rad) X(error_rad) X(motor_torque_Nm) X(u_fes) X(current_mA) X(fatigue_estimate) \
      X(mode) X(status) X(fault)

namespace kneectl::c_fields {

// One field's value across the C / C++ boundary. A C integer read into an
// enumeration saturates at the enumeration's largest code, which validate()
// refuses, so no value wraps around into a valid one (256 is not `none`).
template <typename To, typename From>
[[nodiscard]] constexpr To convert(From v) noexcept {
  if constexpr (std::is_same_v<To, bool>) {
    return v != From{};
  } else if constexpr (std::is_enum_v<To> && std::is_integral_v<From>) {
    using U = std::underlying_type_t<To>;
    constexpr auto top = static_cast<std::uint64_t>(static_cast<U>(~U{}));
    return static_cast<To>(static_cast<U>(static_cast<std::uint64_t>(v) > top ? top : static_cast<std::uint64_t>(v)));
  } else {
    return static_cast<To>(v);
  }
}

#define KNEECTL_TO_C(c, cpp) p.c = convert<std::remove_reference_t<decltype(p.c)>>(k.cpp);
#define KNEECTL_FROM_C(c, cpp) k.cpp = convert<std::remove_reference_t<decltype(k.cpp)>>(p.c);
#define KNEECTL_SAFETY_TO_C(type, name) p.safety.name = convert<type>(k.safety.name);
#define KNEECTL_SAFETY_FROM_C(type, name) \
  k.safety.name = convert<std::remove_reference_t<decltype(k.safety.name)>>(p.safety.name);
#define KNEECTL_SAFETY_ONLY_TO_C(type, name) p.name = convert<type>(k.name);
#define KNEECTL_SAFETY_ONLY_FROM_C(type, name) k.name = convert<std::remove_reference_t<decltype(k.name)>>(p.name);

// Every field of p from k (struct_size is left alone).
template <typename Scalar>
constexpr void to_c(const ControllerConfig<Scalar>& k, kneectl_params& p) noexcept {
  KNEECTL_PARAMS_FIELDS(KNEECTL_TO_C)
  KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY_TO_C)
}
template <typename Scalar>
constexpr void from_c(const kneectl_params& p, ControllerConfig<Scalar>& k) noexcept {
  KNEECTL_PARAMS_FIELDS(KNEECTL_FROM_C)
  KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY_FROM_C)
}
template <typename Scalar>
constexpr void to_c(const ControllerConfig<Scalar>& k, kneectl_options& p) noexcept {
#define KNEECTL_OPTION_X KNEECTL_TO_C
  KNEECTL_OPTIONS_FIELDS(KNEECTL_TO_C)
#undef KNEECTL_OPTION_X
}
template <typename Scalar>
constexpr void from_c(const kneectl_options& p, ControllerConfig<Scalar>& k) noexcept {
#define KNEECTL_OPTION_X KNEECTL_FROM_C
  KNEECTL_OPTIONS_FIELDS(KNEECTL_FROM_C)
#undef KNEECTL_OPTION_X
}
// The safety block alone (the firmware's supervisor probe).
template <typename Scalar>
constexpr void from_c(const kneectl_safety_params& p, SafetyConfig<Scalar>& k) noexcept {
  KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY_ONLY_FROM_C)
}

// One tick's sample in (the C API and the firmware's supervisor probe) and
// its command out.
#define KNEECTL_SAMPLE_FROM_C(name) s.name = convert<decltype(s.name)>(c.name);
#define KNEECTL_COMMAND_TO_C(name) p.name = convert<decltype(p.name)>(k.name);
[[nodiscard]] constexpr SensorSample<float> from_c(const kneectl_sample& c) noexcept {
  SensorSample<float> s{};
  KNEECTL_SAMPLE_FIELDS(KNEECTL_SAMPLE_FROM_C)
  return s;
}
constexpr void to_c(const Command<float>& k, kneectl_command& p) noexcept { KNEECTL_COMMAND_FIELDS(KNEECTL_COMMAND_TO_C) }
#undef KNEECTL_SAMPLE_FROM_C
#undef KNEECTL_COMMAND_TO_C

// The lists cover the structs: the fields' sizes add up to the struct's
// (the C structs have no interior padding; tests/capi/capi_abi_layout_test.cpp
// holds every offset to tests/data/capi_abi_layout.txt).
#define KNEECTL_SIZE_OF(c, cpp) +sizeof(kneectl_params{}.c)
#define KNEECTL_SAFETY_SIZE_OF(type, name) +sizeof(type)
#define KNEECTL_OPTION_SIZE_OF(c, cpp) +sizeof(kneectl_options{}.c)
static_assert(0 KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY_SIZE_OF) == sizeof(kneectl_safety_params),
              "KNEECTL_SAFETY_PARAMS_FIELDS misses a field of kneectl_safety_params");
// Against the whole struct, so a field appended after `safety` (the
// documented way to grow it) that the list forgets fails here. The one
// exception is the tail padding to 8 bytes, which holds no field.
static_assert(sizeof(std::uint32_t) KNEECTL_PARAMS_FIELDS(KNEECTL_SIZE_OF) + sizeof(kneectl_safety_params) ==
                  offsetof(kneectl_params, safety) + sizeof(kneectl_safety_params) &&
              (offsetof(kneectl_params, safety) + sizeof(kneectl_safety_params) + 7) / 8 * 8 == sizeof(kneectl_params),
              "KNEECTL_PARAMS_FIELDS misses a field of kneectl_params");
#define KNEECTL_OPTION_X KNEECTL_OPTION_SIZE_OF
static_assert(sizeof(std::uint32_t) KNEECTL_OPTIONS_FIELDS(KNEECTL_OPTION_SIZE_OF) == sizeof(kneectl_options),
              "KNEECTL_OPTIONS_FIELDS misses a field of kneectl_options");
#undef KNEECTL_OPTION_X
#define KNEECTL_MEMBER_SIZE_OF(name) +sizeof(kneectl_sample{}.name)
static_assert(0 KNEECTL_SAMPLE_FIELDS(KNEECTL_MEMBER_SIZE_OF) == sizeof(kneectl_sample),
              "KNEECTL_SAMPLE_FIELDS misses a field of kneectl_sample");
#undef KNEECTL_MEMBER_SIZE_OF
#define KNEECTL_MEMBER_SIZE_OF(name) +sizeof(kneectl_command{}.name)
static_assert((0 KNEECTL_COMMAND_FIELDS(KNEECTL_MEMBER_SIZE_OF) + 7) / 8 * 8 == sizeof(kneectl_command),
              "KNEECTL_COMMAND_FIELDS misses a field of kneectl_command");
#undef KNEECTL_MEMBER_SIZE_OF
#undef KNEECTL_SIZE_OF
#undef KNEECTL_SAFETY_SIZE_OF
#undef KNEECTL_OPTION_SIZE_OF
#undef KNEECTL_TO_C
#undef KNEECTL_FROM_C
#undef KNEECTL_SAFETY_TO_C
#undef KNEECTL_SAFETY_FROM_C
#undef KNEECTL_SAFETY_ONLY_TO_C
#undef KNEECTL_SAFETY_ONLY_FROM_C

// A field's member path (as ParamError gives it) and its C path.
struct Path {
  const char* member;
  const char* c;
};
#define KNEECTL_PARAM_PATH(c, cpp) {#c, #c},
#define KNEECTL_SAFETY_PATH(type, name) {"safety." #name, "safety." #name},
#define KNEECTL_OPTION_PATH(c, cpp) {#cpp, "options." #c},
// kneectl_params' fields, and the two options kneectl_init() can get wrong
// (the default recovery_threshold, the estimator of a build without one).
inline constexpr Path param_paths[] = {
    KNEECTL_PARAMS_FIELDS(KNEECTL_PARAM_PATH) KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY_PATH)
        KNEECTL_OPTION_PATH(recovery_threshold, scheduler.recovery_threshold)
            KNEECTL_OPTION_PATH(fatigue_source, estimator.enabled)};
// kneectl_options' fields (kneectl_init_with_options() only). A firmware
// build may define KNEECTL_C_OPTION_PATHS=0 to leave these names out (about
// 3 KB of strings, which the string pool keeps in any image that links the C
// API): an option's error then names its bare member ("mass_kg").
#ifndef KNEECTL_C_OPTION_PATHS
#define KNEECTL_C_OPTION_PATHS 1
#endif
#if KNEECTL_C_OPTION_PATHS
inline constexpr Path option_paths[] = {
#define KNEECTL_OPTION_X KNEECTL_OPTION_PATH
    KNEECTL_OPTIONS_FIELDS(KNEECTL_OPTION_PATH)
#undef KNEECTL_OPTION_X
};
#endif
#undef KNEECTL_PARAM_PATH
#undef KNEECTL_SAFETY_PATH
#undef KNEECTL_OPTION_PATH

// member == section "." field (or == field without a section).
[[nodiscard]] constexpr bool is_member(const char* member, const char* section, const char* field) noexcept {
  if (section != nullptr) {
    while (*section != '\0' && *section == *member) {
      ++section;
      ++member;
    }
    if (*section != '\0' || *member != '.') return false;
    ++member;
  }
  while (*field != '\0' && *field == *member) {
    ++field;
    ++member;
  }
  return *field == *member;
}

// The C path of the field e names; e's own name if it is none of the C
// structs' (not reached through the C API: every rule it can break is on one
// of its fields, tests/capi checks each).
template <std::size_t N>
[[nodiscard]] constexpr const char* c_path(const ParamError& e, const Path (&paths)[N]) noexcept {
  for (const Path& p : paths)
    if (is_member(p.member, e.section, e.field)) return p.c;
  return e.field;
}
// A kneectl_params field's path (kneectl_init()).
[[nodiscard]] constexpr const char* c_path(const ParamError& e) noexcept { return c_path(e, param_paths); }
// A kneectl_options or kneectl_params field's path (kneectl_init_with_options()).
[[nodiscard]] constexpr const char* c_option_path(const ParamError& e) noexcept {
#if KNEECTL_C_OPTION_PATHS
  const char* p = c_path(e, option_paths);
  return p != e.field ? p : c_path(e);
#else
  return c_path(e);
#endif
}

}  // namespace kneectl::c_fields
