// The controller's own estimate of activation and fatigue (spec §4 step 6).
// Fatigue cannot be measured on a patient, so the scheduler reads this model
// instead (spec §9.6). It integrates the plant's muscle model (eqs 5–6) with
// the same RK4 and substeps, so with nominal parameters μ̂ equals the plant's
// μ to rounding. Real-time safe.
#pragma once

#include <cstdint>

#include "kneectl/muscle_dynamics.hpp"

namespace kneectl {

template <typename Scalar>
struct FatigueObserverState {
  Scalar activation = Scalar(0);
  Scalar fatigue_deficit = Scalar(0);  // 1 − μ̂
  [[nodiscard]] constexpr Scalar fatigue() const noexcept { return Scalar(1) - fatigue_deficit; }
};

// The observer runs RK4 on the 2-state muscle model with u held, like the
// plant, but written for this model's structure (spec §4 step 6 asks for the
// same RK4, and this is the same RK4, rounded differently):
//  - α' = (u − α)/T_a is linear, so every RK4 stage value of α is
//    u + c_j (α_n − u) with constants c_j, and α_{n+1} − u = R (α_n − u);
//  - δ' = g(α) − m(α) δ is affine in δ for given α, so every stage slope is
//    k_j = G_j − M_j δ_n with G_j, M_j depending on α only.
// Only the final δ update depends on δ, so the ten substeps no longer form
// one long chain of dependent operations; the tick costs about a third.
// rk4_integrate over muscle_rates() is the reference it is tested against.
template <typename Scalar>
class FatigueObserver {
 public:
  // Precondition: substeps >= 1, dt_s > 0, params validated.
  constexpr FatigueObserver(const MuscleDynamicsParams<Scalar>& params, Scalar dt_s, std::uint32_t substeps) noexcept
      : p_(params), substeps_(substeps) {
    const MuscleRateConstants<Scalar> k = MuscleRateConstants<Scalar>::from(params);
    const Scalar h = dt_s / static_cast<Scalar>(substeps);
    const Scalar z = -h * k.inv_activation_tau_per_s;  // h λ of the activation ODE
    const Scalar half(0.5);
    h_ = h;
    half_h_ = half * h;
    sixth_h_ = h / Scalar(6);
    stage2_ = Scalar(1) + half * z;
    stage3_ = Scalar(1) + half * z * stage2_;
    stage4_ = Scalar(1) + z * stage3_;
    growth_ = Scalar(1) + z * (Scalar(1) + z * (half + z * (Scalar(1) / Scalar(6) + z / Scalar(24))));
    g_per_alpha_ = k.one_minus_mu_min * k.inv_fatigue_tau_per_s;
    m_at_rest_ = k.inv_recovery_tau_per_s;
    m_per_alpha_ = k.inv_fatigue_tau_per_s - k.inv_recovery_tau_per_s;
  }

  [[nodiscard]] constexpr const MuscleDynamicsParams<Scalar>& params() const noexcept { return p_; }

  // From t_k to t_{k+1} with the stimulation u held.
  constexpr void advance(FatigueObserverState<Scalar>& s, Scalar u) const noexcept {
    Scalar excess = s.activation - u;  // α_n − u
    Scalar deficit = s.fatigue_deficit;
    for (std::uint32_t n = 0; n < substeps_; ++n) {
      // α at the four RK4 stages, and δ' = g − m δ there.
      const Scalar a1 = u + excess;
      const Scalar a2 = u + stage2_ * excess;
      const Scalar a3 = u + stage3_ * excess;
      const Scalar a4 = u + stage4_ * excess;
      const Scalar m1 = m_at_rest_ + m_per_alpha_ * a1;
      const Scalar m2 = m_at_rest_ + m_per_alpha_ * a2;
      const Scalar m3 = m_at_rest_ + m_per_alpha_ * a3;
      const Scalar m4 = m_at_rest_ + m_per_alpha_ * a4;
      // k_j = G_j − M_j δ_n, from δ_2 = δ_n + h/2 k_1, δ_3 = δ_n + h/2 k_2, δ_4 = δ_n + h k_3.
      const Scalar g1 = g_per_alpha_ * a1;
      const Scalar big_m1 = m1;  // M_1 = m(α_1); named like the others for the sums below
      const Scalar g2 = g_per_alpha_ * a2 - half_h_ * m2 * g1;
      const Scalar big_m2 = m2 * (Scalar(1) - half_h_ * big_m1);
      const Scalar g3 = g_per_alpha_ * a3 - half_h_ * m3 * g2;
      const Scalar big_m3 = m3 * (Scalar(1) - half_h_ * big_m2);
      const Scalar g4 = g_per_alpha_ * a4 - h_ * m4 * g3;
      const Scalar big_m4 = m4 * (Scalar(1) - h_ * big_m3);
      const Scalar sum_g = g1 + Scalar(2) * (g2 + g3) + g4;
      const Scalar sum_m = big_m1 + Scalar(2) * (big_m2 + big_m3) + big_m4;
      deficit += sixth_h_ * (sum_g - sum_m * deficit);
      excess *= growth_;
    }
    s.activation = u + excess;
    s.fatigue_deficit = deficit;
  }

 private:
  MuscleDynamicsParams<Scalar> p_;
  std::uint32_t substeps_;
  Scalar h_{}, half_h_{}, sixth_h_{};
  Scalar stage2_{}, stage3_{}, stage4_{}, growth_{};  // c_2, c_3, c_4 and R of the activation stages
  Scalar g_per_alpha_{}, m_at_rest_{}, m_per_alpha_{};  // g(α) = g_per_alpha α, m(α) = m_at_rest + m_per_alpha α
};

}  // namespace kneectl
