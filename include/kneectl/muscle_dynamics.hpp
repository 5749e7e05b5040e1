// Activation (eq 6) and fatigue (eq 5) rates of the plant, and the constants
// they use. The controller's fatigue observer builds its RK4 from the same
// constants (fatigue_observer.hpp) and is tested against RK4 over these
// rates, so with nominal parameters μ̂ = μ to rounding (spec §4 step 6).
//
// Fatigue is carried as the deficit δ = 1 − μ rather than μ itself: near
// μ ≈ 0.95 a float ulp (6e-8) is comparable to μ's change per substep, and
// float RK4 on μ drifts by half a tick of switch time (spec §6 numerics note).
// δ is small, so its ulp is small too.
#pragma once

#include "kneectl/parameters.hpp"

namespace kneectl {

// The constants of eqs 5–6 in the form the rates use, computed once at
// configuration so the per-substep work is multiplications only (divisions
// dominate the tick's cost otherwise).
template <typename Scalar>
struct MuscleRateConstants {
  Scalar inv_activation_tau_per_s;
  Scalar inv_fatigue_tau_per_s;
  Scalar inv_recovery_tau_per_s;
  Scalar one_minus_mu_min;

  // Precondition: p.validate().ok().
  [[nodiscard]] static constexpr MuscleRateConstants from(const MuscleDynamicsParams<Scalar>& p) noexcept {
    const Scalar one(1);
    return {one / p.activation_tau_s, one / p.fatigue_tau_s, one / p.recovery_tau_s, one - p.mu_min};
  }
};

// Rates of the two muscle states; real-time safe.
template <typename Scalar>
struct MuscleRates {
  Scalar activation_per_s;
  Scalar fatigue_deficit_per_s;  // dδ/dt = −dμ/dt
};

template <typename Scalar>
[[nodiscard]] constexpr MuscleRates<Scalar> muscle_rates(const MuscleRateConstants<Scalar>& k, Scalar activation,
                                                         Scalar fatigue_deficit, Scalar u) noexcept {
  // eq 6: T_a α̇ = u − α
  const Scalar activation_rate = (u - activation) * k.inv_activation_tau_per_s;
  // eq 5 with μ = 1 − δ: dμ/dt = (μ_min − μ) α / T_f + (1 − μ)(1 − α) / T_r
  //   ⇒ dδ/dt = (1 − μ_min − δ) α / T_f − δ (1 − α) / T_r
  const Scalar deficit_rate = (k.one_minus_mu_min - fatigue_deficit) * activation * k.inv_fatigue_tau_per_s -
                              fatigue_deficit * (Scalar(1) - activation) * k.inv_recovery_tau_per_s;
  return {activation_rate, deficit_rate};
}

// ∂/∂(α, δ) of the two rates above (their Jacobian; ∂α̇/∂δ = 0), shared by
// the plant's and the estimator's Jacobians.
template <typename Scalar>
struct MusclePartials {
  Scalar activation_by_activation;  // ∂α̇/∂α
  Scalar deficit_by_activation;     // ∂δ̇/∂α
  Scalar deficit_by_deficit;        // ∂δ̇/∂δ
};

template <typename Scalar>
[[nodiscard]] constexpr MusclePartials<Scalar> muscle_rate_partials(const MuscleRateConstants<Scalar>& k,
                                                                    Scalar activation, Scalar fatigue_deficit) noexcept {
  return {-k.inv_activation_tau_per_s,
          (k.one_minus_mu_min - fatigue_deficit) * k.inv_fatigue_tau_per_s + fatigue_deficit * k.inv_recovery_tau_per_s,
          -activation * k.inv_fatigue_tau_per_s - (Scalar(1) - activation) * k.inv_recovery_tau_per_s};
}

}  // namespace kneectl
