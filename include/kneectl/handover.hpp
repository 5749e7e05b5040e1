// Hand-over between the motor and FES (issue 12): its configuration, its
// state machine and run state (pre-activation, bumpless start, fade), and
// the controller's model of the patient that the blend, the feed-forward
// and a stimulator take-over use: eq 3 per unit activation and inverted, and
// the static holding torque G − τ_p (eqs 1–2 at rest, without the end
// stops), all from plant.hpp's model terms. docs/model.md section 10 has the
// timeline. Off by default: with HandoverConfig{} the controller is the
// paper's, bit for bit. Real-time safe: constant time, no heap.
#pragma once

#include <cmath>
#include <cstdint>

#include "kneectl/parameters.hpp"
#include "kneectl/pdt_scheduler.hpp"
#include "kneectl/plant.hpp"

namespace kneectl {

enum class HandoverType : std::uint8_t {
  instant,  // the outgoing actuator stops in one tick (the paper)
  blend,    // pre-activation, bumpless start, fade (docs/model.md section 10)
};

// The longest pre-activation or fade window (validate(); the loader's range).
inline constexpr double kMaxHandoverWindow_s = 60.0;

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
    // The only place these bounds are written: the C API and the loader
    // (docs/config.md) take them from here.
    if (!(type <= HandoverType::blend)) return {"type", "instant or blend"};
    constexpr Scalar max_s = Scalar(kMaxHandoverWindow_s);
    if (!(preactivate_s >= Scalar(0) && preactivate_s <= max_s)) return {"preactivate_s", "a number in [0, 60] s"};
    if (!(fade_s >= Scalar(0) && fade_s <= max_s)) return {"fade_s", "a number in [0, 60] s"};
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

// Which actuator leads a hand-over under way.
enum class HandoverPhase : std::uint8_t {
  none,
  to_fes,    // FES leads: pre-activation (mode still motor), then the motor's fade
  to_motor,  // the motor leads, the stimulation fades
};

// Run state of a hand-over; part of ControllerState.
struct HandoverState {
  HandoverPhase phase = HandoverPhase::none;
  std::uint32_t ticks_left = 0;  // of a blend's fade
};

// The patient model's figures for one tick: N·m per unit u at this θ, θ̇
// and μ̂ (times the estimator's strength s), its inverse (0 where the muscle
// has next to nothing to give), the muscle's estimated torque at α̂, and the
// feed-forward G(r) − τ_p(r) in N·m and as u.
template <typename Scalar>
struct HandoverModel {
  Scalar per_u_Nm, inv_per_u, muscle_Nm, ff_Nm, ff_u;
};

// `muscle`: estimate the muscle's torque too (a blend, a take-over);
// `feedforward`: the holding torque at the reference.
template <typename Scalar>
[[nodiscard]] inline HandoverModel<Scalar> handover_model(const PlantParams<Scalar>& p, bool feedforward,
                                                          bool muscle, Scalar theta_rad, Scalar theta_rate_rad_s,
                                                          Scalar reference_rad, Scalar fatigue, Scalar strength,
                                                          Scalar activation) noexcept {
  HandoverModel<Scalar> m{};
  // (× s is exact, and folded away, at the observer's s = 1.)
  m.per_u_Nm = muscle_torque_per_activation(p, theta_rad, theta_rate_rad_s) * fatigue * strength;
  if (m.per_u_Nm > Scalar(1e-3)) m.inv_per_u = Scalar(1) / m.per_u_Nm;
  if (muscle) m.muscle_Nm = m.per_u_Nm * activation;
  if (feedforward) {
    m.ff_Nm = holding_torque_Nm(p, reference_rad);
    m.ff_u = m.ff_Nm * m.inv_per_u;
  }
  return m;
}

// The hand-over's state machine over its configuration (built where it is
// used, like the scheduler: it holds nothing the configuration does not).
// Steps 4 and 5 of docs/model.md section 10; the controller starts the
// incoming loop and owns the loops, this owns when and by how much.
template <typename Scalar>
class Handover {
 public:
  constexpr Handover(const HandoverConfig<Scalar>& config, Scalar rate_hz) noexcept
      : config_(config), rate_hz_(rate_hz) {}

  [[nodiscard]] constexpr bool blend() const noexcept { return config_.type == HandoverType::blend; }

  // Step 4: does a hand-over start on this tick, and which actuator leads?
  // FES→motor (fatigue): at the switch, at once, the stimulation fades.
  // Motor→FES: preactivate_s before a boundary that ends a motor phase
  // (`to_boundary` ticks away; 0 for none), or at the switch; a
  // pre-activation's FES loop carries on through the switch. `changed`: the
  // mode switched to `mode` this tick. Returns the phase started, or none.
  HandoverPhase start(HandoverState& s, bool changed, Mode mode, std::uint64_t to_boundary) const noexcept {
    const bool to_motor = changed && mode == Mode::motor;
    if (changed) s.ticks_left = ticks_of(config_.fade_s);
    const bool to_fes = s.phase != HandoverPhase::to_fes &&
                        (changed || (mode == Mode::motor && to_boundary > 0 &&
                                     to_boundary <= ticks_of(config_.preactivate_s)));
    if (!to_motor && !to_fes) return HandoverPhase::none;
    s.phase = to_motor ? HandoverPhase::to_motor : HandoverPhase::to_fes;
    return s.phase;
  }

  // Where the incoming loop starts (bumpless): what both actuators give the
  // knee now, estimated, in the loop's own unit, less the feed-forward.
  [[nodiscard]] static Scalar incoming_target(HandoverPhase phase, const HandoverModel<Scalar>& m,
                                              Scalar applied_torque_Nm) noexcept {
    const Scalar total_Nm = applied_torque_Nm + m.muscle_Nm;
    return phase == HandoverPhase::to_motor ? total_Nm - m.ff_Nm : total_Nm * m.inv_per_u - m.ff_u;
  }

  // Step 5: the outgoing actuator's share, weight 1 during pre-activation
  // and (F − k)/F at the switch + k ticks (F = fade ticks); at weight 0 the
  // hand-over is over. `torque_Nm`, `u_fes`: the leading loop's output in,
  // both actuators' out.
  void fade(HandoverState& s, Mode mode, const HandoverModel<Scalar>& m, Scalar applied_u_fes, Scalar& torque_Nm,
            Scalar& u_fes) const noexcept {
    const std::uint32_t fade_ticks = ticks_of(config_.fade_s);
    const Scalar left = static_cast<Scalar>(s.ticks_left);
    if (s.phase == HandoverPhase::to_fes) {
      // The motor fills the muscle's activation lag: u·(N·m per u) − τ̂_ke.
      const Scalar weight = mode == Mode::motor ? Scalar(1)
                            : fade_ticks > 0    ? left / static_cast<Scalar>(fade_ticks)
                                                : Scalar(0);
      torque_Nm = weight * (u_fes * m.per_u_Nm - m.muscle_Nm);
      if (mode == Mode::motor) return;  // pre-activation: the fade has not begun
    } else {
      // u_{S+k} = u_{S−1} (F − k)/F, as a ratio of the last applied u.
      u_fes = s.ticks_left >= fade_ticks ? (fade_ticks > 0 ? applied_u_fes : Scalar(0))
                                         : applied_u_fes * left / (left + Scalar(1));
    }
    if (s.ticks_left == 0) s.phase = HandoverPhase::none;
    else --s.ticks_left;
  }

 private:
  // Whole ticks of a window in seconds (validated to [0, 60] s), rounded.
  [[nodiscard]] std::uint32_t ticks_of(Scalar seconds) const noexcept {
    return static_cast<std::uint32_t>(seconds * rate_hz_ + Scalar(0.5));
  }

  const HandoverConfig<Scalar>& config_;
  Scalar rate_hz_;
};

}  // namespace kneectl
