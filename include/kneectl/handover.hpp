// Hand-over between the motor and FES (issue 12), and the controller's
// model of the patient that the blend and the feed-forward use: eq 3 inverted
// (the activation that gives a torque) and the static holding torque G − τ_p
// (eqs 1–2 at rest, without the end stops). docs/model.md section 10 has the timeline. Off by default:
// with HandoverConfig{} the controller is the paper's, bit for bit.
// Real-time safe: constant time, no heap.
#pragma once

#include <cmath>
#include <cstdint>

#include "kneectl/parameters.hpp"
#include "kneectl/plant.hpp"

namespace kneectl {

enum class HandoverType : std::uint8_t {
  instant,  // the outgoing actuator stops in one tick (the paper)
  blend,    // pre-activation, bumpless start, fade (docs/model.md section 10)
};

template <typename Scalar>
struct HandoverConfig {
  // blend: FES starts this long before a stage boundary that ends a motor phase.
  Scalar preactivate_s = Scalar(0);
  // blend: the outgoing actuator's command fades to 0 over this window.
  Scalar fade_s = Scalar(0);
  HandoverType type = HandoverType::instant;
  // Adds G(r) − τ_p(r) to the motor (N·m) and, through eq 3 inverted at μ̂, to u.
  bool feedforward = false;

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    // One rule for the three (flash); the loader names the key.
    if (!(type <= HandoverType::blend && preactivate_s >= Scalar(0) && preactivate_s <= Scalar(60) &&
          fade_s >= Scalar(0) && fade_s <= Scalar(60)))
      return {"handover", "type instant or blend, preactivate_s and fade_s in [0, 60] s"};
    return {};
  }
};

// Eq 3 per unit of α μ: the quadriceps torque of a fully active, fresh muscle
// at θ (rad), the knee moving at θ̇ (rad/s; φ̇ = −θ̇).
template <typename Scalar>
[[nodiscard]] inline Scalar muscle_torque_per_activation(const PlantParams<Scalar>& p, Scalar theta_rad,
                                                         Scalar theta_rate_rad_s) noexcept {
  return recruitment_shape_Nm(p.muscle, flexion_rad(p.shank, theta_rad)) * velocity_gain(p.muscle, -theta_rate_rad_s);
}

// The actuator torque that holds the knee still at θ: gravity minus the
// static passive torque, G − τ_p with φ̇ = 0 (signs of eq 1, spec §3). Of
// τ_p only the spring d1 (φ − φ0): the end stops of eq 2 are left out, which
// keeps exp (and newlib's errno) out of the firmware; in the paper plant
// they are under 0.07 N·m for θ in [30°, 70°] (0.54 N·m hanging, 2 N·m straight).
template <typename Scalar>
[[nodiscard]] inline Scalar holding_torque_Nm(const PlantParams<Scalar>& p, Scalar theta_rad) noexcept {
  const Scalar gravity = max_gravity_torque_Nm(p.shank) * std::sin(theta_rad + p.shank.theta_eq_rad);
  return gravity - passive_spring_Nm(p.passive, flexion_rad(p.shank, theta_rad));
}

// Eq 3 inverted: the activation α that gives torque_Nm at θ, θ̇ and fatigue
// μ (in steady state u = α, eq 6); 0 where the muscle has (next to) no
// torque to give, under 1 mN·m per unit activation.
template <typename Scalar>
[[nodiscard]] inline Scalar activation_for_torque(const PlantParams<Scalar>& p, Scalar torque_Nm, Scalar theta_rad,
                                                  Scalar theta_rate_rad_s, Scalar fatigue) noexcept {
  const Scalar per_activation_Nm = muscle_torque_per_activation(p, theta_rad, theta_rate_rad_s) * fatigue;
  return per_activation_Nm > Scalar(1e-3) ? torque_Nm / per_activation_Nm : Scalar(0);
}

// Run state of a hand-over; part of ControllerState.
enum class HandoverPhase : std::uint8_t {
  none,
  to_fes,    // FES leads: pre-activation (mode still motor), then the motor's fade
  to_motor,  // the motor leads, the stimulation fades
};

}  // namespace kneectl
