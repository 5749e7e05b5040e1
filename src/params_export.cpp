#include "params_export.hpp"

#include <cmath>
#include <cstring>

namespace kneectl {
namespace {

float f(double v) { return static_cast<float>(v); }

std::optional<std::string> pid_options(const char* key, const PidConfig<double>& p) {
  const std::string k = std::string("controller.") + key + ".";
  const char* why = ": not in the parameter block (C API v1 has the paper's plain PID only)";
  if (p.anti_windup != AntiWindup::none) return k + "anti_windup" + why;
  if (p.derivative_on != DerivativeOn::error) return k + "derivative_on" + why;
  if (p.tracking_time_constant_s != 0.0) return k + "tracking_time_constant_s" + why;
  if (std::isfinite(p.integral_min)) return k + "integral_min" + why;
  if (std::isfinite(p.integral_max)) return k + "integral_max" + why;
  if (p.derivative_filter_tau_s != 0.0) return k + "derivative_filter_tau_s" + why;
  return std::nullopt;
}

kneectl_pid_params to_c(const PidConfig<double>& p) {
  kneectl_pid_params c;
  std::memset(&c, 0, sizeof c);
  c.kp = f(p.gains.kp);
  c.ki = f(p.gains.ki);
  c.kd = f(p.gains.kd);
  c.output_min = f(p.output_min);
  c.output_max = f(p.output_max);
  return c;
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
  // Fields appended to kneectl_params later start at the C API's defaults;
  // whoever adds one maps its config key here (and the blob's struct_size
  // changes with it, so blobs of the old layout are refused).
  kneectl_default_params(&p);
  p.rate_hz = f(c.rate_hz);
  p.reference.type = static_cast<std::uint32_t>(c.reference.type);
  p.reference.target_rad = f(c.reference.target_rad);
  p.reference.ramp_s = f(c.reference.ramp_s);
  p.reference.slope_rad_s = f(c.reference.slope_rad_s);
  p.reference.offset_rad = f(c.reference.offset_rad);
  p.reference.amplitude_rad = f(c.reference.amplitude_rad);
  p.reference.frequency_hz = f(c.reference.frequency_hz);
  p.motor_pid = to_c(c.motor_pid);
  p.fes_pid = to_c(c.fes_pid);
  p.transfer = static_cast<std::uint32_t>(c.transfer);
  p.scheduler.type = static_cast<std::uint32_t>(c.scheduler.type);
  p.scheduler.fatigue_threshold = f(c.scheduler.fatigue_threshold);
  p.scheduler.dwell_ticks = c.scheduler.dwell_ticks;
  p.scheduler.period_ticks = c.scheduler.period_ticks;
  p.observer.activation_tau_s = f(c.observer.activation_tau_s);
  p.observer.fatigue_tau_s = f(c.observer.fatigue_tau_s);
  p.observer.recovery_tau_s = f(c.observer.recovery_tau_s);
  p.observer.mu_min = f(c.observer.mu_min);
  p.observer.substeps = c.observer_substeps;
  p.stimulator.threshold_current_mA = f(c.stimulator.threshold_current_mA);
  p.stimulator.saturation_current_mA = f(c.stimulator.saturation_current_mA);
  const SafetyConfig<double>& s = c.safety;
  p.safety.max_current_mA = f(s.max_current_mA);
  p.safety.max_torque_Nm = f(s.max_torque_Nm);
  p.safety.max_torque_rate_Nm_s = f(s.max_torque_rate_Nm_s);
  p.safety.theta_min_rad = f(s.theta_min_rad);
  p.safety.theta_max_rad = f(s.theta_max_rad);
  p.safety.theta_margin_rad = f(s.theta_margin_rad);
  p.safety.max_speed_rad_s = f(s.max_speed_rad_s);
  p.safety.max_step_rad = f(s.max_step_rad);
  p.safety.max_repeated_samples = s.max_repeated_samples;
  p.safety.max_missing_samples = s.max_missing_samples;
  p.safety.max_missed_ticks = s.max_missed_ticks;
  p.safety.fault_damping_Nm_s_rad = f(s.fault_damping_Nm_s_rad);

  const char* field = nullptr;
  const char* expected = nullptr;
  if (kneectl_validate_params(&p, &field, &expected) != KNEECTL_OK)
    return std::string("in float, the C API refuses ") + (field ? field : "?") + ": expected " +
           (expected ? expected : "?");
  std::memcpy(&out, &p, sizeof p);
  return std::nullopt;
}

}  // namespace kneectl
