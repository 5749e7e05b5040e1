#include "capi/params_export.hpp"

#include <cmath>
#include <cstring>

#include "kneectl/kneectl_fields.hpp"

namespace kneectl {
namespace {

float f(double v) { return static_cast<float>(v); }

// The PID options (kneectl.h's KNEECTL_PID_OPTIONS_FIELDS) are kneectl_options',
// not the block's: any of them away from its default (off) is refused, by name.
std::optional<std::string> pid_options(const char* key, const PidConfig<double>& p) {
  const std::string k = std::string("controller.") + key + ".";
  const char* why = ": not in the parameter block (C API v1 has the paper's plain PID only)";
  constexpr PidConfig<double> off{};
#define KNEECTL_REFUSE_OPTION(type, name) \
  if (p.name != off.name) return k + #name + why;
  KNEECTL_PID_OPTIONS_FIELDS(KNEECTL_REFUSE_OPTION)
#undef KNEECTL_REFUSE_OPTION
  return std::nullopt;
}

}  // namespace

std::optional<std::string> to_c_params(const Scenario& scenario, kneectl_params& out) {
  const ControllerConfig<double>& c = scenario.loop.controller;
  if (scenario.loop.fatigue_source != FatigueSource::observer)
    return std::string("controller.fatigue_source: plant is simulation only; firmware schedules on its observer");
  if (auto e = pid_options("motor_pid", c.motor_pid)) return e;
  if (auto e = pid_options("fes_pid", c.fes_pid)) return e;
  if (c.handover.type != HandoverType::instant || c.handover.feedforward)
    return std::string("controller.handover / controller.feedforward: not in the parameter block (kneectl_params hands over instantly; kneectl_options carries them)");
  // kneectl_options carries these, the block does not: a firmware loading it
  // would silently run the observer, or hysteresis with the default 0.98.
  if (c.estimator.enabled)
    return std::string("controller.fatigue_source: estimator is not in the parameter block (kneectl_params has the observer only)");
  if (c.scheduler.type == SchedulerType::open_loop)
    return std::string("controller.scheduler.type: open_loop is not in the parameter block (its table is simulation-only)");
  if (c.scheduler.type == SchedulerType::hysteresis &&
      f(c.scheduler.recovery_threshold) != SchedulerConfig<float>{}.recovery_threshold)
    return std::string("controller.scheduler.recovery_threshold: not in the parameter block, which runs hysteresis with ") +
           "the C API's default 0.98";

  kneectl_params p;
  std::memset(&p, 0, sizeof p);  // padding included: byte-identical blobs
  // struct_size and any padding as the C API sets them; the fields from the
  // config (kneectl_fields.hpp's list, so a field appended to kneectl_params
  // is exported with no edit here, and the blob's struct_size changes with it).
  kneectl_default_params(&p);
  c_fields::to_c(c, p);  // every field of kneectl_params, rounded to float

  const char* field = nullptr;
  const char* expected = nullptr;
  if (kneectl_validate_params(&p, &field, &expected) != KNEECTL_OK)
    return std::string("in float, the C API refuses ") + (field ? field : "?") + ": expected " +
           (expected ? expected : "?");
  std::memcpy(&out, &p, sizeof p);
  return std::nullopt;
}

}  // namespace kneectl
