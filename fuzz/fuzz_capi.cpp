// Fuzz target: the C API (include/kneectl/kneectl.h, issue 11). The input
// perturbs kneectl_default_params() field by field (NaN, ±inf, huge, tiny,
// negative, raw bits, enums out of range), then, when kneectl_init() accepts
// the params, drives kneectl_tick_sample() / kneectl_tick() with a sample
// sequence read from the rest of the bytes (θ random walk, jumps, NaN/inf,
// holds, resets; sequence counters repeated or skipped, missed ticks, the stop
// input, kneectl_emergency_stop(), kneectl_clear_fault(), fatigue seeds).
// Every tick is checked against the invariants in check_command(); a
// violation traps. C API v1 (KNEECTL_API_VERSION 1, the safety supervisor).
// Issue 20: kneectl_options perturbed the same way (kneectl_init_with_options),
// and the hostile sequences: a repeated counter with a changed θ, a counter
// that vanishes, missed ticks the counter does not confirm (each must be a
// fault in the same tick), re-init (valid and failed) and reset while
// faulted (the latch must hold), a NULL sample and calls on storage that is
// not initialised (the command must be the safe state), power-on reset.
//
// Byte layout (all reads past the end give 0):
//   [b]: b % 9 perturbations of params, each [field][kind][payload...]; if
//   b & 0x40, then [m] and m % 9 perturbations of kneectl_options; then tick
//   ops of [op][payload...] until the input or the tick budget runs out
//   (op < 240: op % 24 as listed below; op >= 240: the issue 20 sequences).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "fuzz_check.hpp"
#include "kneectl/kneectl.h"
#include "kneectl/kneectl_fields.hpp"

// KNEECTL_FUZZ_VERBOSE=1 in the environment prints the params and every
// tick, for turning a reproducer into a report.

namespace {

// The harness does not tick controllers whose observer runs more RK4 substeps
// than this per tick: kneectl_init() accepts any substeps >= 1 (up to 2^32-1,
// the loader stops at 1e6) and one such tick takes seconds to minutes, which
// libFuzzer would report as a hang over and over (finding F-capi-1 in the
// report; fuzz/README.md). Init, validate and reset are still exercised.
constexpr std::uint32_t kMaxTickedSubsteps = 4096;
// Tick budget per input, in observer substeps, so one input stays well under
// libFuzzer's 1 s timeout with ASan + UBSan.
constexpr std::uint64_t kSubstepBudget = 20'000;
constexpr std::uint64_t kMaxTicks = 1024;

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  [[nodiscard]] bool empty() const { return n_ == 0; }
  std::uint8_t u8() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  template <typename T>
  T raw() {
    unsigned char b[sizeof(T)] = {};
    for (unsigned char& c : b) c = u8();
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

float perturb_float(float current, Bytes& in) {
  switch (in.u8() % 16) {
    case 0: return in.raw<float>();  // any bit pattern, signalling NaNs included
    case 1: return kNaN;
    case 2: return kInf;
    case 3: return -kInf;
    case 4: return 0.0f;
    case 5: return -0.0f;
    case 6: return std::numeric_limits<float>::max();
    case 7: return -std::numeric_limits<float>::max();
    case 8: return std::numeric_limits<float>::denorm_min();
    case 9: return -current;
    case 10: return std::ldexp(current, static_cast<std::int8_t>(in.u8()));  // x 2^k, k in [-128, 127]
    case 11: return current + static_cast<float>(static_cast<std::int8_t>(in.u8())) * 0.01f;
    case 12: return static_cast<float>(static_cast<std::int8_t>(in.u8()));
    case 13: return std::numeric_limits<float>::min();
    case 14: return 1.0f;
    default: return std::numeric_limits<float>::epsilon();
  }
}

template <typename U>
U perturb_uint(U current, Bytes& in) {
  switch (in.u8() % 8) {
    case 0: return in.raw<U>();
    case 1: return 0;
    case 2: return 1;
    case 3: return std::numeric_limits<U>::max();
    case 4: return static_cast<U>(in.u8());
    case 5: return static_cast<U>(current + 1);
    case 6: return static_cast<U>(current * in.u8());
    default: return static_cast<U>(std::numeric_limits<U>::max() - in.u8());
  }
}

// One field of a C struct, by its type (the field lists hold every field).
struct FieldRef {
  float* f32 = nullptr;
  std::uint32_t* u32 = nullptr;
  std::uint64_t* u64 = nullptr;
};
template <typename T>
FieldRef ref(T& v) {
  FieldRef r;
  if constexpr (std::is_same_v<T, float>) r.f32 = &v;
  else if constexpr (std::is_same_v<T, std::uint32_t>) r.u32 = &v;
  else r.u64 = &v;
  return r;
}

// small_codes: small values more often than raw ones (0..3 reach every choice of an enumeration).
void perturb_one(const FieldRef& r, Bytes& in, bool small_codes) {
  if (r.f32 != nullptr) *r.f32 = perturb_float(*r.f32, in);
  else if (r.u32 != nullptr) *r.u32 = small_codes && (in.u8() & 1) != 0 ? in.u8() % 4u : perturb_uint(*r.u32, in);
  else *r.u64 = perturb_uint(*r.u64, in);
}

// Every field of kneectl_params, from the lists that declare them
// (kneectl.h, kneectl_fields.hpp): a field added there is fuzzed here.
void perturb(kneectl_params& p, Bytes& in) {
#define KNEECTL_FUZZ_PARAM(c, cpp) ref(p.c),
#define KNEECTL_FUZZ_SAFETY(type, name) ref(p.safety.name),
  const FieldRef fields[] = {ref(p.struct_size), KNEECTL_PARAMS_FIELDS(KNEECTL_FUZZ_PARAM)
                                 KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_FUZZ_SAFETY)};
#undef KNEECTL_FUZZ_PARAM
#undef KNEECTL_FUZZ_SAFETY
  perturb_one(fields[in.u8() % (sizeof fields / sizeof fields[0])], in, false);
}

void perturb(kneectl_options& o, Bytes& in) {
#define KNEECTL_FUZZ_OPTION(c, cpp) ref(o.c),
#define KNEECTL_OPTION_X KNEECTL_FUZZ_OPTION
  const FieldRef fields[] = {ref(o.struct_size), KNEECTL_OPTIONS_FIELDS(KNEECTL_FUZZ_OPTION)};
#undef KNEECTL_OPTION_X
#undef KNEECTL_FUZZ_OPTION
  perturb_one(fields[in.u8() % (sizeof fields / sizeof fields[0])], in, true);
}

// The command an error return must leave: the safe state (kneectl.h).
bool is_safe_command(const kneectl_command& c) {
  return c.current_mA == 0.0f && c.u_fes == 0.0f && c.motor_torque_Nm == 0.0f &&
         (c.status & KNEECTL_STATUS_FAULT) != 0 && c.fault != KNEECTL_FAULT_NONE;
}

// The supervisor's view of the sample source, mirrored from kneectl.h's
// rules, so the harness knows when a sample must be a fault in its tick.
struct SourceMirror {
  bool known = false;  // a counter has been seen since init, reset or clear
  std::uint32_t last_sequence = 0;
  float last_theta = 0.0f;

  // Must this sample latch sample_inconsistent (if nothing else did first)?
  [[nodiscard]] bool inconsistent(const kneectl_sample& s) const {
    if (!std::isfinite(s.theta_rad) || !known) return false;  // non-finite is its own fault, checked first
    if (s.has_sequence == 0) return true;
    const std::uint32_t advance = s.sequence - last_sequence;
    const std::uint32_t elapsed = s.missed_ticks == UINT32_MAX ? UINT32_MAX : s.missed_ticks + 1u;
    if (advance == 0 && !(s.theta_rad == last_theta)) return true;  // the supervisor compares with ==
    return s.missed_ticks > 0 && advance < elapsed;
  }
  void after_tick(const kneectl_sample& s) {
    if (!std::isfinite(s.theta_rad)) return;
    const bool fresh = !(s.has_sequence != 0 && known && s.sequence == last_sequence);
    if (!fresh) return;
    last_sequence = s.sequence;
    last_theta = s.theta_rad;
    known = known || s.has_sequence != 0;
  }
  void after_clear(const kneectl_sample& s) {
    known = s.has_sequence != 0;
    last_sequence = s.sequence;
    last_theta = s.theta_rad;
  }
};

// Known findings (the report, fuzz/README.md): params kneectl_init() accepts
// but under which reported floats go NaN while the actuators stay safe (both
// off, status output_not_finite). The harness skips only the NaN checks of
// reference_rad and fatigue_estimate under them, so the fuzzer keeps looking
// for other faults; KNEECTL_FUZZ_STRICT=1 in the environment turns the skips
// off (for checking a fix).
//  F-capi-2: the observer's RK4 outside its stability region: h/τ above 2.5
//    for one of its time constants (classic RK4's real-axis bound is 2.785),
//    h = 1/rate_hz/substeps in float as the controller computes it; e.g.
//    rate_hz below 1/FLT_MAX makes h = inf, τ = 1e-38 makes h/τ huge, and a
//    τ below 1/FLT_MAX makes 1/τ = inf even where h/τ is small, and rates
//    beyond 1e9/s overflow the observer's precomputed polynomials: μ̂ NaN.
//  F-capi-3: t_k = k / rate_hz, or 2π f t_k of the sine, not finite (tiny
//    rate_hz, frequency_hz near FLT_MAX): the reference is 0·inf or sin(inf).
//  F-capi-5 (issue 20's campaign, the first with kneectl_options): with
//    fatigue_source estimator, a sample claiming ~4e9 missed ticks latches
//    ticks_missed, and the estimator's one-step prediction over the
//    100-tick catch-up turns μ̂ NaN in that same tick. Outputs safe (fault
//    latched, 0 mA). corpus/fuzz_capi/finding_estimator_catch_up_nan.bin.
bool strict() {
  static const bool on = std::getenv("KNEECTL_FUZZ_STRICT") != nullptr;
  return on;
}

bool observer_stable(const kneectl_params& p) {
  const float h = 1.0f / p.rate_hz / static_cast<float>(p.observer.substeps);
  const float fastest = std::min({p.observer.activation_tau_s, p.observer.fatigue_tau_s, p.observer.recovery_tau_s});
  const float z = h / fastest;
  // The rate constants 1/τ themselves overflow for τ below 1/FLT_MAX.
  const bool inverses_finite = std::isfinite(1.0f / p.observer.activation_tau_s) &&
                               std::isfinite(1.0f / p.observer.fatigue_tau_s) &&
                               std::isfinite(1.0f / p.observer.recovery_tau_s);
  // The precomputed RK4 stage polynomials multiply up to four rates and four
  // h: with rates beyond 1e9/s (or rate_hz beyond 1e9) their products
  // overflow float even where h/τ is small (rate_hz = FLT_MAX, T_f = FLT_MIN).
  const bool scale_ok = p.rate_hz <= 1e9f && 1.0f / fastest <= 1e9f;
  return strict() || (std::isfinite(z) && z <= 2.5f && inverses_finite && scale_ok);
}

bool reference_time_finite(const kneectl_params& p, std::uint64_t tick) {
  const float t = static_cast<float>(tick) / p.rate_hz;
  const bool sine_ok = p.reference.type != KNEECTL_REFERENCE_SINE ||
                       std::isfinite(2.0f * 3.14159265f * p.reference.frequency_hz * t) ||
                       (std::isfinite(p.reference.frequency_hz * 8.0f) && t == 0.0f);
  return strict() || (std::isfinite(t) && sine_ok);
}

bool is_nan(float x) { return std::isnan(x); }

bool verbose() {
  static const bool on = std::getenv("KNEECTL_FUZZ_VERBOSE") != nullptr;
  return on;
}

void print_params(const kneectl_params& p) {
  std::fprintf(stderr,
               "safety: I_max=%.9g T_max=%.9g T_rate=%.9g theta[%.9g, %.9g] margin=%.9g speed=%.9g step=%.9g "
               "repeated=%u missing=%u missed=%u damping=%.9g struct_size=%u\n",
               double(p.safety.max_current_mA), double(p.safety.max_torque_Nm), double(p.safety.max_torque_rate_Nm_s),
               double(p.safety.theta_min_rad), double(p.safety.theta_max_rad), double(p.safety.theta_margin_rad),
               double(p.safety.max_speed_rad_s), double(p.safety.max_step_rad), p.safety.max_repeated_samples,
               p.safety.max_missing_samples, p.safety.max_missed_ticks, double(p.safety.fault_damping_Nm_s_rad),
               p.struct_size);
  std::fprintf(stderr,
               "params: rate_hz=%.9g reference{type=%u target=%.9g ramp_s=%.9g slope=%.9g offset=%.9g amp=%.9g "
               "freq=%.9g} motor_pid{%.9g %.9g %.9g [%.9g, %.9g]} fes_pid{%.9g %.9g %.9g [%.9g, %.9g]} "
               "scheduler{type=%u dwell=%llu period=%llu threshold=%.9g} transfer=%u observer{Ta=%.9g Tf=%.9g "
               "Tr=%.9g mu_min=%.9g substeps=%u} stimulator{It=%.9g Is=%.9g}\n",
               double(p.rate_hz), p.reference.type, double(p.reference.target_rad), double(p.reference.ramp_s),
               double(p.reference.slope_rad_s), double(p.reference.offset_rad), double(p.reference.amplitude_rad),
               double(p.reference.frequency_hz), double(p.motor_pid.kp), double(p.motor_pid.ki),
               double(p.motor_pid.kd), double(p.motor_pid.output_min), double(p.motor_pid.output_max),
               double(p.fes_pid.kp), double(p.fes_pid.ki), double(p.fes_pid.kd), double(p.fes_pid.output_min),
               double(p.fes_pid.output_max), p.scheduler.type,
               static_cast<unsigned long long>(p.scheduler.dwell_ticks),
               static_cast<unsigned long long>(p.scheduler.period_ticks), double(p.scheduler.fatigue_threshold),
               p.transfer, double(p.observer.activation_tau_s), double(p.observer.fatigue_tau_s),
               double(p.observer.recovery_tau_s), double(p.observer.mu_min), p.observer.substeps,
               double(p.stimulator.threshold_current_mA), double(p.stimulator.saturation_current_mA));
}

void print_command(float theta, const kneectl_command& c) {
  std::fprintf(stderr,
               "tick %llu: theta=%.9g -> r=%.9g e=%.9g torque=%.9g u=%.9g I=%.9g mu=%.9g mode=%u stage=%llu "
               "status=0x%x\n",
               static_cast<unsigned long long>(c.tick), double(theta), double(c.reference_rad), double(c.error_rad),
               double(c.motor_torque_Nm), double(c.u_fes), double(c.current_mA), double(c.fatigue_estimate), c.mode,
               static_cast<unsigned long long>(c.stage), c.status);
}

// The invariants of one tick's command (kneectl.h, safety_supervisor.hpp).
void check_command(const kneectl_params& p, bool stable, const kneectl_sample& in, const kneectl_command& c,
                   float previous_torque_Nm) {
  constexpr std::uint32_t known_status = (1u << 15) - 1u;
  const bool faulted = c.fault != KNEECTL_FAULT_NONE;
  KNEECTL_FUZZ_CHECK(c.mode == KNEECTL_MODE_MOTOR || c.mode == KNEECTL_MODE_FES);
  KNEECTL_FUZZ_CHECK((c.status & ~known_status) == 0u);
  KNEECTL_FUZZ_CHECK(c.fault <= KNEECTL_FAULT_STIMULATOR);
  KNEECTL_FUZZ_CHECK(((c.status & KNEECTL_STATUS_FAULT) != 0) == faulted);
  // A bad sample is a fault in the same tick.
  if (!std::isfinite(in.theta_rad)) KNEECTL_FUZZ_CHECK(faulted);
  if (in.emergency_stop != 0) KNEECTL_FUZZ_CHECK(faulted);
  if (in.missed_ticks > p.safety.max_missed_ticks) KNEECTL_FUZZ_CHECK(faulted);

  // The actuator commands: finite, within the caps (≤ 130 mA), u in [0, 1].
  KNEECTL_FUZZ_CHECK(std::isfinite(c.motor_torque_Nm));
  KNEECTL_FUZZ_CHECK(std::isfinite(c.u_fes));
  KNEECTL_FUZZ_CHECK(std::isfinite(c.current_mA));
  KNEECTL_FUZZ_CHECK(c.u_fes >= 0.0f && c.u_fes <= 1.0f);
  KNEECTL_FUZZ_CHECK(c.current_mA >= 0.0f && c.current_mA <= p.safety.max_current_mA && c.current_mA <= 130.0f);
  KNEECTL_FUZZ_CHECK(std::fabs(c.motor_torque_Nm) <= p.safety.max_torque_Nm);
  if (c.u_fes == 0.0f) KNEECTL_FUZZ_CHECK(c.current_mA == 0.0f);
  if (faulted) {
    // The safe state in the very tick: no stimulation, no torque (or the
    // configured damping torque, bounded above).
    KNEECTL_FUZZ_CHECK(c.u_fes == 0.0f && c.current_mA == 0.0f);
    if (p.safety.fault_damping_Nm_s_rad == 0.0f) KNEECTL_FUZZ_CHECK(c.motor_torque_Nm == 0.0f);
  } else if ((c.status & KNEECTL_STATUS_HANDOVER) != 0) {
    // A blend (kneectl_options) drives both actuators on purpose.
    KNEECTL_FUZZ_CHECK((c.status & (KNEECTL_STATUS_MEASUREMENT_NOT_FINITE | KNEECTL_STATUS_OUTPUT_NOT_FINITE)) == 0);
  } else {
    // The inactive actuator is exactly 0.
    if (c.mode == KNEECTL_MODE_MOTOR) KNEECTL_FUZZ_CHECK(c.u_fes == 0.0f);
    // kneectl.h's one exception (was finding F-capi-4): with a torque slew
    // limit the motor torque ramps down in FES mode (after a clear that
    // followed a damping torque, or at a switch from motor to FES) instead of
    // stepping to 0, because a step would break the limit the caller set; it
    // must then not grow, in strict mode too.
    if (c.mode == KNEECTL_MODE_FES) {
      if ((c.status & KNEECTL_STATUS_TORQUE_RATE_LIMITED) != 0)
        KNEECTL_FUZZ_CHECK(std::fabs(c.motor_torque_Nm) <= std::fabs(previous_torque_Nm));
      else
        KNEECTL_FUZZ_CHECK(c.motor_torque_Nm == 0.0f);
    }
    KNEECTL_FUZZ_CHECK((c.status & (KNEECTL_STATUS_MEASUREMENT_NOT_FINITE | KNEECTL_STATUS_OUTPUT_NOT_FINITE)) == 0);
    if (c.mode == KNEECTL_MODE_FES && c.u_fes > 0.0f)
      KNEECTL_FUZZ_CHECK(c.u_fes >= p.fes_pid.output_min && c.u_fes <= p.fes_pid.output_max);
  }

  // No NaN out: the error r - θ is NaN only when θ is.
  if (reference_time_finite(p, c.tick)) {
    KNEECTL_FUZZ_CHECK(!is_nan(c.reference_rad));
    KNEECTL_FUZZ_CHECK(!is_nan(c.error_rad) || is_nan(in.theta_rad));
  }
  if (stable) {
    KNEECTL_FUZZ_CHECK(!is_nan(c.fatigue_estimate));
    KNEECTL_FUZZ_CHECK(c.fatigue_estimate >= -1e-4f && c.fatigue_estimate <= 1.0f + 1e-4f);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  kneectl_params p;
  kneectl_default_params(&p);
  const std::uint8_t first = in.u8();
  for (unsigned n = first % 9u; n > 0; --n) perturb(p, in);
  kneectl_options o;
  kneectl_default_options(&o);
  const bool with_options = (first & 0x40u) != 0;
  if (with_options)
    for (unsigned n = in.u8() % 9u; n > 0; --n) perturb(o, in);

  kneectl_controller ctrl;
  std::memset(&ctrl, 0xA5, sizeof ctrl);  // garbage storage, as a C caller may have
  kneectl_command cmd;
  std::memset(&cmd, 0x5A, sizeof cmd);  // a command full of old values
  KNEECTL_FUZZ_CHECK(kneectl_tick(nullptr, 0.0f, &cmd) == KNEECTL_ERROR_NULL);
  KNEECTL_FUZZ_CHECK(is_safe_command(cmd));
  KNEECTL_FUZZ_CHECK(kneectl_tick(&ctrl, 0.0f, nullptr) == KNEECTL_ERROR_NULL);
  std::memset(&cmd, 0x5A, sizeof cmd);
  KNEECTL_FUZZ_CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
  KNEECTL_FUZZ_CHECK(is_safe_command(cmd) && cmd.fault == KNEECTL_FAULT_INVALID_CALL);

  if (verbose()) print_params(p);
  const char* field = nullptr;
  const char* expected = nullptr;
  const auto init_now = [&] { return with_options ? kneectl_init_with_options(&ctrl, &p, &o) : kneectl_init(&ctrl, &p); };
  const kneectl_error valid =
      with_options ? kneectl_validate_options(&p, &o, &field, &expected) : kneectl_validate_params(&p, &field, &expected);
  const kneectl_error init = init_now();
  KNEECTL_FUZZ_CHECK(valid == init);
  if (init != KNEECTL_OK) {
    KNEECTL_FUZZ_CHECK(init == KNEECTL_ERROR_INVALID_PARAMS || init == KNEECTL_ERROR_STRUCT_SIZE);
    KNEECTL_FUZZ_CHECK(field != nullptr && expected != nullptr && field[0] != '\0' && expected[0] != '\0');
    std::memset(&cmd, 0x5A, sizeof cmd);
    KNEECTL_FUZZ_CHECK(kneectl_tick(&ctrl, 0.0f, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
    KNEECTL_FUZZ_CHECK(is_safe_command(cmd));
    KNEECTL_FUZZ_CHECK(kneectl_reset(&ctrl) == KNEECTL_ERROR_NOT_INITIALIZED);
    return 0;
  }
  if (p.observer.substeps > kMaxTickedSubsteps) return 0;

  const std::uint64_t max_ticks = std::min<std::uint64_t>(kMaxTicks, kSubstepBudget / p.observer.substeps);
  const bool stable = observer_stable(p);
  std::uint64_t expected_tick = 0;  // the least tick the next command may carry
  std::uint64_t ticks_run = 0;
  std::uint32_t latched = KNEECTL_FAULT_NONE;  // the first cause, until a clear or reset
  bool stop_requested = false;
  kneectl_sample sample{};
  std::uint32_t sequence_step = 1;
  float last_reference = 0.0f;
  float previous_torque = 0.0f;
  SourceMirror source{};
  // A valid re-init keeps the latched cause and starts the tick count, the
  // rate limit's memory and the sensor-counter rule afresh.
  const auto reinit_keeps_the_latch = [&] {
    KNEECTL_FUZZ_CHECK(init_now() == KNEECTL_OK);
    std::uint32_t cause = 99;
    KNEECTL_FUZZ_CHECK(kneectl_fault(&ctrl, &cause, nullptr) == KNEECTL_OK && cause == latched);
    expected_tick = 0;
    previous_torque = 0.0f;
    source = SourceMirror{};
  };
  const auto run = [&](float th) {
    sample.theta_rad = th;
    if (sample.has_sequence != 0) sample.sequence += sequence_step;
    sequence_step = 1;
    const bool bare = sample.has_sequence == 0 && sample.missed_ticks == 0 && sample.emergency_stop == 0;
    const kneectl_sample used = sample;
    const bool must_fault = source.inconsistent(used);
    KNEECTL_FUZZ_CHECK((bare ? kneectl_tick(&ctrl, th, &cmd) : kneectl_tick_sample(&ctrl, &used, &cmd)) == KNEECTL_OK);
    if (verbose()) print_command(th, cmd);
    // A sample that contradicts its source is a fault in its own tick.
    if (must_fault) KNEECTL_FUZZ_CHECK(cmd.fault != KNEECTL_FAULT_NONE && cmd.current_mA == 0.0f);
    source.after_tick(used);
    // Time runs on over reported missed ticks.
    KNEECTL_FUZZ_CHECK(cmd.tick >= expected_tick && cmd.tick - expected_tick <= used.missed_ticks);
    expected_tick = cmd.tick + 1;
    // F-capi-5 (below): the estimator's μ̂ may go NaN in a tick that latched
    // a fault already (a catch-up over a huge missed-tick claim); the
    // outputs are safe, so only the NaN check stands aside.
    const bool estimator_faulted = with_options && o.fatigue_source == KNEECTL_FATIGUE_SOURCE_ESTIMATOR &&
                                   cmd.fault != KNEECTL_FAULT_NONE && !strict();
    check_command(p, stable && !estimator_faulted, used, cmd, previous_torque);
    previous_torque = cmd.motor_torque_Nm;
    if (stop_requested) KNEECTL_FUZZ_CHECK(cmd.fault != KNEECTL_FAULT_NONE);
    stop_requested = false;
    // A latched fault stays, with its first cause, until cleared.
    if (latched != KNEECTL_FAULT_NONE) KNEECTL_FUZZ_CHECK(cmd.fault == latched);
    latched = cmd.fault;
    std::uint32_t cause = 99;
    KNEECTL_FUZZ_CHECK(kneectl_fault(&ctrl, &cause, nullptr) == KNEECTL_OK && cause == latched);
    if (std::isfinite(cmd.reference_rad)) last_reference = cmd.reference_rad;
    sample.missed_ticks = 0;
    ++ticks_run;
  };
  while (!in.empty() && ticks_run < max_ticks) {
    const std::uint8_t op = in.u8();
    if (op >= 240) {  // issue 20: the hostile sequences
      switch (op - 240) {
        case 0:  // the next sample repeats the counter with a changed θ
          sequence_step = 0;
          sample.theta_rad += static_cast<float>(1 + in.u8() % 100) * 1e-3f;
          break;
        case 1: sample.has_sequence = 0; break;  // the counter vanishes
        case 2:  // missed ticks the counter will not confirm (it advances by 1)
          sample.missed_ticks = 1u + in.u8() % 6u;
          break;
        case 3: {  // a valid re-init: the latch survives it
          reinit_keeps_the_latch();
          continue;
        }
        case 4: {  // a failed re-init: safe commands until a good one, which keeps the latch
          kneectl_params bad = p;
          bad.rate_hz = 1.0f;
          KNEECTL_FUZZ_CHECK(kneectl_init(&ctrl, &bad) == KNEECTL_ERROR_INVALID_PARAMS);
          std::memset(&cmd, 0x5A, sizeof cmd);
          KNEECTL_FUZZ_CHECK(kneectl_tick_sample(&ctrl, &sample, &cmd) == KNEECTL_ERROR_NOT_INITIALIZED);
          KNEECTL_FUZZ_CHECK(is_safe_command(cmd));
          if (latched != KNEECTL_FAULT_NONE) KNEECTL_FUZZ_CHECK(cmd.fault == latched);
          reinit_keeps_the_latch();
          continue;
        }
        case 5: {  // a NULL sample: the safe command, and a latched invalid_call
          std::memset(&cmd, 0x5A, sizeof cmd);
          KNEECTL_FUZZ_CHECK(kneectl_tick_sample(&ctrl, nullptr, &cmd) == KNEECTL_ERROR_NULL);
          KNEECTL_FUZZ_CHECK(is_safe_command(cmd));
          if (latched == KNEECTL_FAULT_NONE) latched = KNEECTL_FAULT_INVALID_CALL;
          KNEECTL_FUZZ_CHECK(cmd.fault == latched);
          continue;
        }
        case 6:  // the explicit power-on
          KNEECTL_FUZZ_CHECK(kneectl_power_on_reset(&ctrl) == KNEECTL_OK);
          expected_tick = 0;
          previous_torque = 0.0f;
          latched = KNEECTL_FAULT_NONE;
          stop_requested = false;
          source = SourceMirror{};
          continue;
        default: break;  // a tick with the sample unchanged
      }
      run(sample.theta_rad);
      continue;
    }
    switch (op % 24) {
      case 6: sample.theta_rad = in.raw<float>(); break;  // jump to any bit pattern
      case 7: sample.theta_rad = kNaN; break;
      case 8: sample.theta_rad = kInf; break;
      case 9: sample.theta_rad = -kInf; break;
      case 10: {  // hold: the same θ for a while (a stuck sensor)
        for (unsigned k = in.u8() % 64u; k > 0 && ticks_run < max_ticks; --k) run(sample.theta_rad);
        break;
      }
      case 11: sample.theta_rad = (op & 0x10) != 0 ? 1e30f : -1e30f; break;
      case 12:  // a reset keeps a latched fault (issue 20)
        KNEECTL_FUZZ_CHECK(kneectl_reset(&ctrl) == KNEECTL_OK);
        expected_tick = 0;
        previous_torque = 0.0f;
        source = SourceMirror{};
        continue;
      case 13: sample.theta_rad = last_reference; break;  // perfect tracking
      case 14: sample.theta_rad += static_cast<float>(static_cast<std::int8_t>(in.u8())) * 0.1f; break;
      case 15: {  // a ramp: the same step for many ticks
        const float step = static_cast<float>(static_cast<std::int8_t>(in.u8())) * 1e-3f;
        for (unsigned k = in.u8() * 4u; k > 0 && ticks_run < max_ticks; --k) run(sample.theta_rad + step);
        break;
      }
      case 16: sample.has_sequence = sample.has_sequence != 0 ? 0u : 1u; break;
      case 17: {  // the next sample's counter: repeated (0), skipped, or any value
        const std::uint8_t b = in.u8();
        sequence_step = (b & 0x80) != 0 ? in.raw<std::uint32_t>() : b % 8u;
        break;
      }
      case 18: {  // missed ticks reported with the next sample
        const std::uint8_t b = in.u8();
        sample.missed_ticks = (b & 0x80) != 0 ? in.raw<std::uint32_t>() : b % 8u;
        break;
      }
      case 19: sample.emergency_stop = sample.emergency_stop != 0 ? 0u : 1u; break;
      case 20:
        KNEECTL_FUZZ_CHECK(kneectl_emergency_stop(&ctrl) == KNEECTL_OK);
        stop_requested = true;
        if (latched == KNEECTL_FAULT_NONE) latched = KNEECTL_FAULT_EMERGENCY_STOP;
        continue;
      case 21: {  // clear the fault with the current sample
        std::uint32_t blocking = 99;
        const std::uint32_t was = latched;
        const kneectl_error rc = kneectl_clear_fault(&ctrl, &sample, &blocking);
        if (verbose())
          std::fprintf(stderr, "clear_fault(theta=%.9g, stop=%u) -> %d, blocking %u (latched %u)\n",
                       double(sample.theta_rad), sample.emergency_stop, static_cast<int>(rc), blocking, latched);
        KNEECTL_FUZZ_CHECK(rc == KNEECTL_OK || rc == KNEECTL_ERROR_CLEAR_REFUSED);
        if (rc == KNEECTL_OK) {
          // With no fault latched a clear is OK whatever the sample (kneectl.h).
          if (was != KNEECTL_FAULT_NONE) KNEECTL_FUZZ_CHECK(std::isfinite(sample.theta_rad) && sample.emergency_stop == 0);
          if (was != KNEECTL_FAULT_NONE) source.after_clear(sample);
          latched = KNEECTL_FAULT_NONE;
          stop_requested = false;
        } else {
          KNEECTL_FUZZ_CHECK(latched != KNEECTL_FAULT_NONE && blocking != KNEECTL_FAULT_NONE);
        }
        std::uint32_t cause = 99;
        KNEECTL_FUZZ_CHECK(kneectl_fault(&ctrl, &cause, nullptr) == KNEECTL_OK && cause == latched);
        continue;
      }
      case 22: {  // seed the fatigue estimate (in range or refused)
        const float mu = perturb_float(1.0f, in);
        const float activation = perturb_float(0.0f, in);
        const kneectl_error rc = kneectl_seed_fatigue_estimate(&ctrl, mu, activation);
        KNEECTL_FUZZ_CHECK(rc == KNEECTL_OK || rc == KNEECTL_ERROR_OUT_OF_RANGE);
        if (rc == KNEECTL_OK) {
          float now = -1.0f;
          KNEECTL_FUZZ_CHECK(kneectl_fatigue_estimate(&ctrl, &now) == KNEECTL_OK && std::isfinite(now));
        }
        continue;
      }
      case 23: break;  // a tick with the sample unchanged
      default:  // a random walk step, scaled by the op
        sample.theta_rad +=
            static_cast<float>(static_cast<std::int8_t>(in.u8())) * 1e-5f * static_cast<float>(1 + op % 6);
        if (!std::isfinite(sample.theta_rad)) sample.theta_rad = 0.0f;  // walk back from NaN/inf
        break;
    }
    run(sample.theta_rad);
  }
  return 0;
}
