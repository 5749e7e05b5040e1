// Activation (eq 6) and fatigue (eq 5) rates, shared by the plant and the
// controller's fatigue observer so that both integrate the very same
// expressions (spec §4 step 6: with nominal parameters μ̂ = μ).
//
// Fatigue is carried as the deficit δ = 1 − μ rather than μ itself: near
// μ ≈ 0.95 a float ulp (6e-8) is comparable to μ's change per substep, and
// float RK4 on μ drifts by half a tick of switch time (spec §6 numerics note).
// δ is small, so its ulp is small too.
#pragma once

#include "kneectl/parameters.hpp"

namespace kneectl {

// Rates of the two muscle states; real-time safe.
template <typename Scalar>
struct MuscleRates {
  Scalar activation_per_s;
  Scalar fatigue_deficit_per_s;  // dδ/dt = −dμ/dt
};

template <typename Scalar>
[[nodiscard]] constexpr MuscleRates<Scalar> muscle_rates(const MuscleDynamicsParams<Scalar>& p, Scalar activation,
                                                         Scalar fatigue_deficit, Scalar u) noexcept {
  const Scalar one(1);
  // eq 6: T_a α̇ = u − α
  const Scalar activation_rate = (u - activation) / p.activation_tau_s;
  // eq 5 with μ = 1 − δ: dμ/dt = (μ_min − μ) α / T_f + (1 − μ)(1 − α) / T_r
  //   ⇒ dδ/dt = (1 − μ_min − δ) α / T_f − δ (1 − α) / T_r
  const Scalar deficit_rate = (one - p.mu_min - fatigue_deficit) * activation / p.fatigue_tau_s -
                              fatigue_deficit * (one - activation) / p.recovery_tau_s;
  return {activation_rate, deficit_rate};
}

}  // namespace kneectl
