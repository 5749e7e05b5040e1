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

namespace detail {
// c[0] + c[1] e + … + c[4] e⁴, for the observer's stage sums below.
template <typename Scalar>
struct QuarticInExcess {
  Scalar c[5]{};

  [[nodiscard]] constexpr Scalar operator()(Scalar e) const noexcept {
    return c[0] + e * (c[1] + e * (c[2] + e * (c[3] + e * c[4])));
  }
  // (a + b e) · this; the caller keeps the degree ≤ 4.
  [[nodiscard]] constexpr QuarticInExcess times(Scalar a, Scalar b) const noexcept {
    QuarticInExcess r{};
    r.c[0] = a * c[0];
    for (int i = 1; i < 5; ++i) r.c[i] = a * c[i] + b * c[i - 1];
    return r;
  }
  [[nodiscard]] constexpr QuarticInExcess plus(const QuarticInExcess& o, Scalar weight) const noexcept {
    QuarticInExcess r{};
    for (int i = 0; i < 5; ++i) r.c[i] = c[i] + weight * o.c[i];
    return r;
  }
};
}  // namespace detail

// The observer runs RK4 on the 2-state muscle model with u held, like the
// plant, but written for this model's structure (spec §4 step 6 asks for the
// same RK4, and this is the same RK4, rounded differently). With e = α − u:
//  - α' = −e/T_a is linear, so at the four RK4 stages of a substep
//    α = u + c_j e_n with constants c_j, and e_{n+1} = R e_n;
//  - δ' = g(α) − m(α) δ with g, m affine in α, so each stage slope is
//    k_j = G_j − M_j δ_n where G_j, M_j are polynomials in e_n of degree j
//    whose coefficients depend on u only.
// So once per tick the stage sums SG = G_1 + 2G_2 + 2G_3 + G_4 and SM (the
// same in M) become two quartics in e, and each substep is two Horner
// evaluations and δ_{n+1} = δ_n + h/6 (SG(e_n) − SM(e_n) δ_n).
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
    stage_[0] = Scalar(1);
    stage_[1] = Scalar(1) + half * z;
    stage_[2] = Scalar(1) + half * z * stage_[1];
    stage_[3] = Scalar(1) + z * stage_[2];
    growth_ = Scalar(1) + z * (Scalar(1) + z * (half + z * (Scalar(1) / Scalar(6) + z / Scalar(24))));
    g_per_alpha_ = k.one_minus_mu_min * k.inv_fatigue_tau_per_s;
    m_at_rest_ = k.inv_recovery_tau_per_s;
    m_per_alpha_ = k.inv_fatigue_tau_per_s - k.inv_recovery_tau_per_s;
  }

  [[nodiscard]] constexpr const MuscleDynamicsParams<Scalar>& params() const noexcept { return p_; }

  // From t_k to t_{k+1} with the stimulation u held.
  constexpr void advance(FatigueObserverState<Scalar>& s, Scalar u) const noexcept {
    using Quartic = detail::QuarticInExcess<Scalar>;
    const Scalar one(1);
    // g and m at stage j, as a + b e.
    const Scalar g_u = g_per_alpha_ * u;
    const Scalar m_u = m_at_rest_ + m_per_alpha_ * u;
    Scalar g_slope[4], m_slope[4];
    for (int j = 0; j < 4; ++j) {
      g_slope[j] = g_per_alpha_ * stage_[j];
      m_slope[j] = m_per_alpha_ * stage_[j];
    }
    // δ_2 = δ_n + h/2 k_1, δ_3 = δ_n + h/2 k_2, δ_4 = δ_n + h k_3, and
    // k_j = g_j − m_j δ_j  ⇒  G_j = g_j − w_j m_j G_{j−1}, M_j = m_j (1 − w_j M_{j−1}).
    const Scalar weight[4] = {Scalar(0), half_h_, half_h_, h_};
    Quartic big_g{{g_u, g_slope[0]}};
    Quartic big_m{{m_u, m_slope[0]}};
    Quartic sum_g = big_g, sum_m = big_m;
    for (int j = 1; j < 4; ++j) {
      const Quartic g_j{{g_u, g_slope[j]}};
      big_g = g_j.plus(big_g.times(-weight[j] * m_u, -weight[j] * m_slope[j]), one);
      const Quartic one_minus{{one - weight[j] * big_m.c[0], -weight[j] * big_m.c[1], -weight[j] * big_m.c[2],
                               -weight[j] * big_m.c[3], -weight[j] * big_m.c[4]}};
      big_m = one_minus.times(m_u, m_slope[j]);
      const Scalar rk4_weight = j == 3 ? one : Scalar(2);
      sum_g = sum_g.plus(big_g, rk4_weight);
      sum_m = sum_m.plus(big_m, rk4_weight);
    }

    Scalar excess = s.activation - u;  // e_n
    Scalar deficit = s.fatigue_deficit;
    for (std::uint32_t n = 0; n < substeps_; ++n) {
      deficit += sixth_h_ * (sum_g(excess) - sum_m(excess) * deficit);
      excess *= growth_;
    }
    s.activation = u + excess;
    s.fatigue_deficit = deficit;
  }

 private:
  MuscleDynamicsParams<Scalar> p_;
  std::uint32_t substeps_;
  Scalar h_{}, half_h_{}, sixth_h_{};
  Scalar stage_[4]{};  // c_1 … c_4: α − u at each RK4 stage over α_n − u
  Scalar growth_{};    // R: e_{n+1} / e_n
  Scalar g_per_alpha_{}, m_at_rest_{}, m_per_alpha_{};  // g(α) = g_per_alpha α, m(α) = m_at_rest + m_per_alpha α
};

}  // namespace kneectl
