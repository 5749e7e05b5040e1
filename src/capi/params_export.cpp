#include "capi/params_export.hpp"

#include <cstring>

#include "kneectl/kneectl_fields.hpp"

namespace kneectl {
namespace {

bool same_in_float(const MuscleDynamicsParams<double>& a, const MuscleDynamicsParams<double>& b) {
  const auto f = [](double v) { return static_cast<float>(v); };
  return f(a.activation_tau_s) == f(b.activation_tau_s) && f(a.fatigue_tau_s) == f(b.fatigue_tau_s) &&
         f(a.recovery_tau_s) == f(b.recovery_tau_s) && f(a.mu_min) == f(b.mu_min);
}

}  // namespace

std::optional<std::string> to_c_params(const Scenario& scenario, kneectl_params& params, kneectl_options& options) {
  const ControllerConfig<double>& c = scenario.loop.controller;
  // What the C API has no way to express (simulation-only features). Anything
  // else is carried, and judged by the C API's own validation below.
  if (scenario.loop.fatigue_source == FatigueSource::plant)
    return std::string("controller.fatigue_source: plant is simulation only (the true μ of the simulated patient)");
  if (c.scheduler.type == SchedulerType::open_loop)
    return std::string("controller.scheduler.type: open_loop is simulation only (its table is not in the C API)");
  if (c.reference.type == ReferenceType::table)
    return std::string("controller.reference.type: table is simulation only (the C API has ramp_hold, ramp and sine)");
  // The C API has one muscle model: the observer's time constants are the model's.
  if (!same_in_float(c.observer, c.model.muscle.dynamics))
    return std::string("controller.fatigue_observer: differs from controller.model.muscle, and the C API has one "
                       "muscle model (kneectl_params.observer)");

  kneectl_params p;
  kneectl_options o;
  std::memset(&p, 0, sizeof p);
  std::memset(&o, 0, sizeof o);
  // struct_size as the C API sets it; every field from the config through
  // kneectl_fields.hpp's lists, so a field appended to either struct is
  // exported with no edit here.
  kneectl_default_params(&p);
  kneectl_default_options(&o);
  c_fields::to_c(c, p);  // rounded to float
  c_fields::to_c(c, o);

  // The stimulation config (issue 22) is not in the C API, which runs the
  // defaults: a config that sets it is refused rather than run otherwise.
  const StimulationConfig<double> sd{};
  const auto& s = c.stimulation;
  if (s.on_stimulator_fault != sd.on_stimulator_fault)
    return std::string("controller.safety.on_stimulator_fault: not in the C API, which has the motor take over");
  if (s.max_current_rate_mA_s != sd.max_current_rate_mA_s)
    return std::string("controller.safety.max_current_rate_mA_s: not in the C API (no current slew limit)");
  if (s.channel != sd.channel || s.ramp_pulses != sd.ramp_pulses || s.pulse_width_us != sd.pulse_width_us ||
      s.interphase_us != sd.interphase_us || s.frequency_hz != sd.frequency_hz ||
      s.max_charge_per_phase_uC != sd.max_charge_per_phase_uC || s.electrode_area_cm2 != sd.electrode_area_cm2 ||
      s.max_rms_current_density_mA_cm2 != sd.max_rms_current_density_mA_cm2)
    return std::string("stimulation: not in the C API, which runs the default pulse and its limits");

  const char* field = nullptr;
  const char* expected = nullptr;
  if (kneectl_validate_options(&p, &o, &field, &expected) != KNEECTL_OK)
    return std::string("in float, the C API refuses ") + (field ? field : "?") + ": expected " +
           (expected ? expected : "?");
  std::memcpy(&params, &p, sizeof p);
  std::memcpy(&options, &o, sizeof o);
  return std::nullopt;
}

}  // namespace kneectl
