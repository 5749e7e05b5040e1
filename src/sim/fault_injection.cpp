#include "sim/fault_injection.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "sim/seeded_rng.hpp"

namespace kneectl {

FaultInjector::FaultInjector(const FaultConfig& config)
    : c_(config), rng_state_(config.seed), u_delay_line_(config.fes_delay_ticks, 0.0) {}

double FaultInjector::gaussian() noexcept {
  if (spare_normal_) {
    const double z = *spare_normal_;
    spare_normal_.reset();
    return z;
  }
  const double r = std::sqrt(-2.0 * std::log(rng::uniform_open0(rng_state_)));
  const double phi = 2.0 * std::numbers::pi * rng::uniform_open0(rng_state_);
  spare_normal_ = r * std::sin(phi);
  return r * std::cos(phi);
}

SensorSample<double> FaultInjector::sense(std::uint64_t tick, const PlantState<double>& x) noexcept {
  // The noise stream advances every tick whatever else happens, so one fault's
  // timing does not change another's draws.
  const double noise_rad = c_.noise_rad > 0.0 ? c_.noise_rad * gaussian() : 0.0;
  if (have_last_ && c_.frozen_from_tick && tick >= *c_.frozen_from_tick) return last_;

  SensorSample<double> s{};
  s.has_sequence = true;
  // The sensor samples once a tick whether or not the controller runs, so
  // its counter is the tick's: over missed ticks it advances with them.
  s.sequence = static_cast<std::uint32_t>(tick);
  double theta_rad = x[state_index::theta];
  if (have_last_ && c_.stuck_from_tick && tick >= *c_.stuck_from_tick) {
    theta_rad = last_.theta_rad;  // stuck: the value holds, the counter does not
  } else {
    if (c_.noise_rad > 0.0) theta_rad += noise_rad;
    if (c_.quantisation_rad > 0.0) theta_rad = c_.quantisation_rad * std::round(theta_rad / c_.quantisation_rad);
  }
  s.theta_rad = theta_rad;
  last_ = s;
  have_last_ = true;
  // A spike and a dropout spoil this sample only; a stuck sensor keeps the value before them.
  if (c_.spike_tick && tick == *c_.spike_tick) s.theta_rad += c_.spike_rad;
  if (c_.dropout_from_tick && tick >= *c_.dropout_from_tick && tick - *c_.dropout_from_tick < c_.dropout_ticks)
    s.theta_rad = std::numeric_limits<double>::quiet_NaN();
  return s;
}

bool FaultInjector::skip_tick(std::uint64_t tick) noexcept {
  return c_.missed_from_tick && tick >= *c_.missed_from_tick && tick - *c_.missed_from_tick < c_.missed_ticks;
}

bool FaultInjector::clear_fault_at(std::uint64_t tick) noexcept {
  return c_.clear_fault_tick && tick == *c_.clear_fault_tick;
}

StimulatorFault FaultInjector::stimulator_fault_at(std::uint64_t tick) noexcept {
  if (c_.electrode_error_tick && tick == *c_.electrode_error_tick) return StimulatorFault::electrode_error;
  if (c_.link_lost_tick && tick == *c_.link_lost_tick) return StimulatorFault::link_lost;
  return StimulatorFault::none;
}

bool FaultInjector::stimulator_off(std::uint64_t tick) const noexcept {
  return (c_.electrode_error_tick && tick >= *c_.electrode_error_tick) ||
         (c_.link_lost_tick && tick >= *c_.link_lost_tick);
}

PlantInput<double> FaultInjector::actuate(std::uint64_t tick, const PlantInput<double>& commanded) noexcept {
  PlantInput<double> u = commanded;
  // An electrode off or a stopped device: nothing reaches the muscle,
  // whatever was commanded (the controller commands 0 from the same tick).
  if (stimulator_off(tick)) u.u_fes = 0.0;
  if (!u_delay_line_.empty()) {
    u.u_fes = u_delay_line_[delay_head_];
    u_delay_line_[delay_head_] = commanded.u_fes;
    delay_head_ = (delay_head_ + 1) % u_delay_line_.size();
  }
  if (tick >= c_.disturbance_from_tick) u.motor_torque_Nm += c_.disturbance_Nm;
  return u;
}

}  // namespace kneectl
