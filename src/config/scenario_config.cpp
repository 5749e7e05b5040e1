#include "config/scenario_config.hpp"

#include <limits>

namespace kneectl {

// to_string() of the config enums: config_schema.cpp, from the loader's option tables.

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
