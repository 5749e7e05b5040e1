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
// Σ c[i][k] eⁱ uᵏ over i + k ≤ 4: the observer's RK4 stage sums as
// polynomials in the activation excess e and the stimulation u. Only used at
// configuration time.
template <typename Scalar>
struct QuarticInExcessAndU {
  Scalar c[5][5]{};

  // (a + b u + d e) · this; the caller keeps the total degree ≤ 4.
  [[nodiscard]] constexpr QuarticInExcessAndU times(Scalar a, Scalar b, Scalar d) const noexcept {
    QuarticInExcessAndU r{};
    for (int i = 0; i < 5; ++i) {
      for (int k = 0; i + k < 5; ++k) {
        r.c[i][k] = a * c[i][k];
        if (k > 0) r.c[i][k] += b * c[i][k - 1];
        if (i > 0) r.c[i][k] += d * c[i - 1][k];
      }
    }
    return r;
  }
  [[nodiscard]] constexpr QuarticInExcessAndU plus(const QuarticInExcessAndU& o, Scalar weight) const noexcept {
    QuarticInExcessAndU r{};
    for (int i = 0; i < 5; ++i)
      for (int k = 0; i + k < 5; ++k) r.c[i][k] = c[i][k] + weight * o.c[i][k];
    return r;
  }
};

// The same polynomial packed for the tick: the u-coefficients of e⁰ … e⁴,
// highest power of u first (Horner order), 5 + 4 + 3 + 2 + 1 of them.
template <typename Scalar>
struct PackedQuartic {
  Scalar coefficient[15]{};

  constexpr explicit PackedQuartic(const QuarticInExcessAndU<Scalar>& q) noexcept {
    int n = 0;
    for (int i = 0; i < 5; ++i)
      for (int k = 4 - i; k >= 0; --k) coefficient[n++] = q.c[i][k];
  }
  constexpr PackedQuartic() noexcept = default;

  // The coefficients of e⁰ … e⁴ at this u.
  constexpr void at_u(Scalar u, Scalar (&in_e)[5]) const noexcept {
    int n = 0;
    for (int i = 0; i < 5; ++i) {
      Scalar v = coefficient[n++];
      for (int k = 4 - i; k > 0; --k) v = v * u + coefficient[n++];
      in_e[i] = v;
    }
  }
};
}  // namespace detail

// The observer runs RK4 on the 2-state muscle model with u held, like the
// plant, but written for this model's structure (spec §4 step 6 asks for the
// same RK4, and this is the same RK4, rounded differently). With e = α − u:
//  - α' = −e/T_a is linear, so at the four RK4 stages of a substep
//    α = u + c_j e_n with constants c_j, and e_{n+1} = R e_n;
//  - δ' = g(α) − m(α) δ with g, m affine in α, so each stage slope is
//    k_j = G_j − M_j δ_n where G_j, M_j are polynomials in e_n and u of total
//    degree j with constant coefficients.
// So the stage sums SG = G_1 + 2G_2 + 2G_3 + G_4 and SM (the same in M) are
// built once, at configuration; a tick evaluates their coefficients in e at
// its u, and each substep is two quartics in e_n (Horner) and
// δ_{n+1} = δ_n + h/6 (SG(e_n) − SM(e_n) δ_n).
// rk4_integrate over muscle_rates() is the reference it is tested against.
template <typename Scalar>
class FatigueObserver {
 public:
  // Precondition: substeps >= 1, dt_s > 0, params validated.
  constexpr FatigueObserver(const MuscleDynamicsParams<Scalar>& params, Scalar dt_s, std::uint32_t substeps) noexcept
      : p_(params), substeps_(substeps) {
    using Poly = detail::QuarticInExcessAndU<Scalar>;
    const MuscleRateConstants<Scalar> k = MuscleRateConstants<Scalar>::from(params);
    const Scalar one(1), half(0.5);
    const Scalar h = dt_s / static_cast<Scalar>(substeps);
    const Scalar z = -h * k.inv_activation_tau_per_s;  // h λ of the activation ODE
    sixth_h_ = h / Scalar(6);
    growth_ = one + z * (one + z * (half + z * (one / Scalar(6) + z / Scalar(24))));
    // α − u at the stages, over α_n − u: c_1 … c_4.
    const Scalar stage[4] = {one, one + half * z, one + half * z * (one + half * z),
                             one + z * (one + half * z * (one + half * z))};
    // g(α) = g_per_alpha α and m(α) = m_at_rest + m_per_alpha α, at α = u + c_j e.
    const Scalar g_per_alpha = k.one_minus_mu_min * k.inv_fatigue_tau_per_s;
    const Scalar m_at_rest = k.inv_recovery_tau_per_s;
    const Scalar m_per_alpha = k.inv_fatigue_tau_per_s - k.inv_recovery_tau_per_s;
    Poly unit{};
    unit.c[0][0] = one;
    const auto g_at = [&](int j) { return unit.times(Scalar(0), g_per_alpha, g_per_alpha * stage[j]); };
    // δ_2 = δ_n + h/2 k_1, δ_3 = δ_n + h/2 k_2, δ_4 = δ_n + h k_3, and
    // k_j = g_j − m_j δ_j  ⇒  G_j = g_j − w_j m_j G_{j−1}, M_j = m_j (1 − w_j M_{j−1}).
    const Scalar weight[4] = {Scalar(0), half * h, half * h, h};
    Poly big_g = g_at(0);
    Poly big_m = unit.times(m_at_rest, m_per_alpha, m_per_alpha * stage[0]);
    Poly sum_g = big_g, sum_m = big_m;
    for (int j = 1; j < 4; ++j) {
      const Scalar w = weight[j];
      big_g = g_at(j).plus(big_g.times(-w * m_at_rest, -w * m_per_alpha, -w * m_per_alpha * stage[j]), one);
      big_m = unit.plus(big_m, -w).times(m_at_rest, m_per_alpha, m_per_alpha * stage[j]);
      const Scalar rk4_weight = j == 3 ? one : Scalar(2);
      sum_g = sum_g.plus(big_g, rk4_weight);
      sum_m = sum_m.plus(big_m, rk4_weight);
    }
    sum_g_ = detail::PackedQuartic<Scalar>(sum_g);
    sum_m_ = detail::PackedQuartic<Scalar>(sum_m);
  }

  [[nodiscard]] constexpr const MuscleDynamicsParams<Scalar>& params() const noexcept { return p_; }

  // From t_k to t_{k+1} with the stimulation u held.
  constexpr void advance(FatigueObserverState<Scalar>& s, Scalar u) const noexcept {
    Scalar g[5], m[5];  // SG and SM as quartics in e at this u
    sum_g_.at_u(u, g);
    sum_m_.at_u(u, m);
    Scalar excess = s.activation - u;  // e_n
    Scalar deficit = s.fatigue_deficit;
    for (std::uint32_t n = 0; n < substeps_; ++n) {
      const Scalar sg = g[0] + excess * (g[1] + excess * (g[2] + excess * (g[3] + excess * g[4])));
      const Scalar sm = m[0] + excess * (m[1] + excess * (m[2] + excess * (m[3] + excess * m[4])));
      deficit += sixth_h_ * (sg - sm * deficit);
      excess *= growth_;
    }
    s.activation = u + excess;
    s.fatigue_deficit = deficit;
  }

 private:
  MuscleDynamicsParams<Scalar> p_;
  std::uint32_t substeps_;
  Scalar sixth_h_{};
  Scalar growth_{};  // R: e_{n+1} / e_n
  detail::PackedQuartic<Scalar> sum_g_{}, sum_m_{};
};

}  // namespace kneectl
