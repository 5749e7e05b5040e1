#include "config/scenario_config.hpp"

#include <limits>

namespace kneectl {

const char* to_string(Integrator integrator) noexcept {
  switch (integrator) {
    case Integrator::rk4: return "rk4";
    case Integrator::cvode: return "cvode";
    case Integrator::rk4_adaptive: return "rk4-adaptive";
  }
  return "?";
}

const char* to_string(SchedulerType type) noexcept {
  switch (type) {
    case SchedulerType::pdt: return "pdt";
    case SchedulerType::fes_only: return "fes_only";
    case SchedulerType::robot_only: return "motor_only";  // the config word; robot_only is its alias
    case SchedulerType::hysteresis: return "hysteresis";
    case SchedulerType::open_loop: return "open_loop";
  }
  return "?";
}

const char* to_string(ReferenceType type) noexcept {
  switch (type) {
    case ReferenceType::ramp_hold: return "ramp_hold";
    case ReferenceType::ramp: return "ramp";
    case ReferenceType::sine: return "sine";
    case ReferenceType::table: return "table";
  }
  return "?";
}

const char* to_string(TransferPolicy policy) noexcept {
  switch (policy) {
    case TransferPolicy::hold: return "hold";
    case TransferPolicy::reset: return "reset";
  }
  return "?";
}

const char* to_string(FatigueSource source) noexcept {
  switch (source) {
    case FatigueSource::observer: return "observer";
    case FatigueSource::plant: return "plant";
    case FatigueSource::estimator: return "estimator";
  }
  return "?";
}

double Scenario::reference_settled_s() const noexcept {
  const ReferenceConfig<double>& r = loop.controller.reference;
  switch (r.type) {
    case ReferenceType::ramp_hold:
      return r.ramp_s;
    case ReferenceType::ramp:
      // slope · t reaches the cap at target / slope; a slope away from the cap never does.
      if (r.slope_rad_s != 0.0 && r.target_rad / r.slope_rad_s >= 0.0) return r.target_rad / r.slope_rad_s;
      return r.slope_rad_s == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    case ReferenceType::sine:
    case ReferenceType::table:
      return 0.0;
  }
  return 0.0;
}

bool Scenario::has_faults() const noexcept {
  const FaultConfig& f = faults;
  return f.noise_rad > 0.0 || f.quantisation_rad > 0.0 || f.stuck_from_tick || f.frozen_from_tick ||
         f.dropout_from_tick || f.spike_tick || f.missed_from_tick || f.fes_delay_ticks > 0 ||
         f.disturbance_Nm != 0.0 || f.clear_fault_tick ||
         f.electrode_error_tick || f.link_lost_tick;
}

}  // namespace kneectl
