// The firmware-grade form of the fatigue estimator (issue 24): the same
// extended Kalman filter as fatigue_estimator.hpp (states θ, ω, α, δ, s and,
// with a disturbance density > 0, d), the same model, Q, R, Joseph-form
// correction and second-order covariance transition, written for a
// Cortex-M4F's tick budget. fatigue_estimator.hpp stays the reference form:
// the host builds it, and tests/core/fast_estimator_test.cpp runs both forms
// tick by tick on the same commands and samples.
//
// The shortcuts, each exact in real arithmetic unless said otherwise:
//  1. P is symmetric: only its upper triangle is stored (21 numbers for the
//     six states instead of 25 + 5 + 1) and updated, so no symmetrising pass.
//     The reference updates both triangles and averages them; the two differ
//     by rounding only.
//  2. The Jacobian A has 11 structural non-zeros of 36 (θ̇ = ω; ω̇ on every
//     state; α̇ on α; δ̇ on α, δ; s and d constant), so F = I + A + A²/2 has
//     dense rows θ and ω, two entries in row δ, one in row α, and identity
//     rows s and d. F P Fᵀ is formed with these entries only (about 130
//     multiply-adds against 2 · 6³ for dense products). The zero terms the
//     reference adds are exact zeros, so this is rounding-equal to it.
//  3. The disturbance is F's sixth column, g = (I + A Δt/2) e1 Δt/J, like the
//     reference's block formulas (docs/model.md section 12): the same matrix.
//  4. The mean: RK4 over the same right-hand side with fewer substeps (the
//     one approximation beyond rounding). The reference takes the plant's
//     (10 per 10 ms tick); this form takes steps of at most kMaxMeanStep_s,
//     one per tick at 100 Hz. Why that is enough: on the knee the fastest
//     eigenvalue of A is below |λ| = 15 /s (stiffness at most ~150 N·m/rad
//     over J = 0.77 kg·m², the damping d2/J = 5.2 /s, 1/T_a = 3.8 /s), so
//     with h = 10 ms |hλ| <= 0.15 and RK4's relative local error on a mode,
//     (hλ)^5/5!, is <= 6.3e-7 of each tick's change; the angle correction
//     (σ = 0.1°) keeps it from accumulating. Measured on the tired patient
//     (tests/core/fast_estimator_test.cpp): μ̂ within 2.7e-7 of the
//     reference in double; in float both forms' rounding (~6e-6) dominates.
//     Two steps (5 ms) cut the double figure to 1.7e-8 and cost ~1,000
//     instructions a tick more on the Cortex-M4F: over the 5,000 budget.
//  5. The terms at the start of the span (sin ψ, the end-stop exponentials,
//     eq 3's shape) serve both the first RK4 stage and the Jacobian.
//  6. exp, sin and cos are fast_math.hpp's (float: ≤ 4e-7 relative for exp,
//     ≤ 3e-7 absolute for sin and cos; no errno; double: std::).
// The covariance keeps the reference's one second-order step per tick: it
// already is the fewest substeps (docs/model.md section 13 gives the error).
// Fixed-size arrays only, noexcept, no heap: real-time safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "kneectl/fast_math.hpp"
#include "kneectl/fatigue_estimator.hpp"
#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/parameters.hpp"
#include "kneectl/plant.hpp"

namespace kneectl {

// The largest RK4 step of the fast form's mean (s); shortcut 4 above.
inline constexpr double kMaxMeanStep_s = 0.01;

namespace fast_estimator_detail {
inline constexpr int kStates = 6;  // θ, ω, α, δ, s, d
inline constexpr int kDisturbance = 5;
// Index of P(i, j), i <= j, in the row-by-row upper triangle.
[[nodiscard]] constexpr int upper(int i, int j) noexcept { return i * (2 * kStates - 1 - i) / 2 + j; }
[[nodiscard]] constexpr int packed(int i, int j) noexcept { return i <= j ? upper(i, j) : upper(j, i); }
inline constexpr int kPacked = kStates * (kStates + 1) / 2;  // 21
}  // namespace fast_estimator_detail

// Run state of the fast form: the estimate [θ, ω, α, δ, s], d̂ (N·m; 0
// without the disturbance state) and P's upper triangle over the six states
// (d's row and column stay 0 without it). Trivially copyable.
template <typename Scalar>
struct FastFatigueEstimatorState {
  Scalar z[estimator_index::size] = {Scalar(0), Scalar(0), Scalar(0), Scalar(0), Scalar(1)};
  Scalar disturbance_Nm = Scalar(0);
  Scalar p[fast_estimator_detail::kPacked]{};
  bool started = false;

  [[nodiscard]] constexpr Scalar fatigue() const noexcept { return Scalar(1) - z[estimator_index::fatigue_deficit]; }
  [[nodiscard]] constexpr Scalar activation() const noexcept { return z[estimator_index::activation]; }
  [[nodiscard]] constexpr Scalar strength() const noexcept { return z[estimator_index::strength]; }
  [[nodiscard]] constexpr Scalar disturbance() const noexcept { return disturbance_Nm; }
  // P(i, j) for any i, j in [0, 6).
  [[nodiscard]] constexpr Scalar covariance(int i, int j) const noexcept {
    return p[fast_estimator_detail::packed(i, j)];
  }
  [[nodiscard]] Scalar fatigue_std() const noexcept {
    const int i = static_cast<int>(estimator_index::fatigue_deficit);
    return std::sqrt(std::max(covariance(i, i), Scalar(0)));
  }
  [[nodiscard]] Scalar strength_std() const noexcept {
    const int i = static_cast<int>(estimator_index::strength);
    return std::sqrt(std::max(covariance(i, i), Scalar(0)));
  }
  [[nodiscard]] bool finite() const noexcept {
    bool ok = std::isfinite(disturbance_Nm);
    for (const Scalar v : z) ok = ok && std::isfinite(v);
    for (const Scalar v : p) ok = ok && std::isfinite(v);
    return ok;
  }
};

template <typename Scalar>
class FastFatigueEstimator {
 public:
  // Precondition: model and config validated, dt_s > 0. `substeps` (the
  // plant's, which the reference's mean takes) is not used: the mean takes
  // steps of at most kMaxMeanStep_s (shortcut 4).
  FastFatigueEstimator(const PlantParams<Scalar>& model, const FatigueEstimatorConfig<Scalar>& config, Scalar dt_s,
                       std::uint32_t /*substeps*/) noexcept
      : m_(model),
        muscle_(MuscleRateConstants<Scalar>::from(model.muscle.dynamics)),
        max_gravity_torque_Nm_(max_gravity_torque_Nm(model.shank)),
        inv_inertia_per_kgm2_(Scalar(1) / model.shank.inertia_kgm2),
        dt_s_(dt_s),
        mean_substeps_(mean_substeps_for(dt_s)),
        r_(config.angle_noise_rad * config.angle_noise_rad),
        disturbance_q_(config.disturbance_noise_Nm_per_sqrt_s * config.disturbance_noise_Nm_per_sqrt_s),
        with_disturbance_(config.disturbance_noise_Nm_per_sqrt_s > Scalar(0)) {
    const Scalar torque_noise = config.torque_noise_Nm_sqrt_s * inv_inertia_per_kgm2_;
    omega_q_ = torque_noise * torque_noise;
    activation_q_ = config.activation_noise_per_sqrt_s * config.activation_noise_per_sqrt_s;
    recovery_q_ = config.recovery_noise_per_sqrt_s * config.recovery_noise_per_sqrt_s;
    fatigue_q_per_activation_ = config.fatigue_noise_per_sqrt_s * config.fatigue_noise_per_sqrt_s;
    strength_q_ = config.strength_noise_per_sqrt_s * config.strength_noise_per_sqrt_s;
    initial_strength_variance_ = config.initial_strength_std * config.initial_strength_std;
    disturbance_limit_Nm_ = disturbance_limit_Nm(model);
  }

  [[nodiscard]] bool with_disturbance() const noexcept { return with_disturbance_; }
  [[nodiscard]] std::uint32_t mean_substeps() const noexcept { return mean_substeps_; }

  void reset(FastFatigueEstimatorState<Scalar>& s) const noexcept {
    s = FastFatigueEstimatorState<Scalar>{};
    s.p[upper(kS, kS)] = initial_strength_variance_;
  }

  // As FatigueEstimator::correct: H = e0, Joseph form, on the upper triangle.
  void correct(FastFatigueEstimatorState<Scalar>& s, Scalar theta_rad) const noexcept {
    if (!std::isfinite(theta_rad)) return;
    if (!s.started) {
      s.started = true;
      s.z[kTheta] = theta_rad;
      s.z[kOmega] = Scalar(0);
      for (int j = 0; j < kStates; ++j) {
        s.p[fast_estimator_detail::packed(kTheta, j)] = Scalar(0);
        s.p[fast_estimator_detail::packed(kOmega, j)] = Scalar(0);
      }
      s.p[upper(kTheta, kTheta)] = r_;
      s.p[upper(kOmega, kOmega)] = Scalar(kInitialOmegaStd_rad_s * kInitialOmegaStd_rad_s);
      return;
    }
    const int n = states();
    Scalar p0[kStates];  // P's row 0 (= column 0) before the update
    for (int j = 0; j < n; ++j) p0[j] = s.p[upper(0, j)];
    const Scalar innovation = theta_rad - s.z[kTheta];
    const Scalar inv_s = Scalar(1) / (p0[0] + r_);
    Scalar k[kStates];
    Scalar m0[kStates];  // M(i, 0) of M = (I − K H) P
    for (int i = 0; i < n; ++i) k[i] = p0[i] * inv_s;
    for (int i = 0; i < n; ++i) m0[i] = p0[i] - k[i] * p0[0];
    // P ← M (I − K H)ᵀ + R K Kᵀ, element (i, j): (P_ij − K_i P_0j) − M_i0 K_j + R K_i K_j.
    for (int i = 0; i < n; ++i) {
      Scalar* row = &s.p[upper(i, 0)];  // P(i, j) is row[j] for j >= i (upper() is linear in j)
      const Scalar rk = r_ * k[i];
      for (int j = i; j < n; ++j) row[j] = (row[j] - k[i] * p0[j]) - m0[i] * k[j] + rk * k[j];
    }
    for (int i = 0; i < estimator_index::size; ++i) s.z[i] += k[i] * innovation;
    if (with_disturbance_) s.disturbance_Nm += k[kDisturbance] * innovation;
    clamp_to_ranges(s);
  }

  // As FatigueEstimator::predict: the mean by RK4 (shortcut 4), P ← F P Fᵀ + Q
  // with F = I + A Δt + (A Δt)²/2 over the structural non-zeros (2, 3).
  void predict(FastFatigueEstimatorState<Scalar>& s, Scalar motor_torque_Nm, Scalar u_fes,
               std::uint32_t ticks = 1) const noexcept {
    const Scalar span_s = ticks == 1 ? dt_s_ : dt_s_ * static_cast<Scalar>(ticks);
    const Scalar joint_torque_Nm = with_disturbance_ ? motor_torque_Nm + s.disturbance_Nm : motor_torque_Nm;
    const Scalar strength = s.z[kS];
    Mean x{{s.z[kTheta], s.z[kOmega], s.z[kAlpha], s.z[kDelta]}};
    Terms t0{};
    Mean k = derivative(x, joint_torque_Nm, u_fes, strength, &t0);  // substep 0's first stage
    const Jacobian a = jacobian(x, t0, strength, span_s);

    // The mean: RK4 as rk4.hpp's, the stages in one loop over one
    // out-of-line right-hand side (one copy of its code, not four); the
    // first stage reuses t0 (shortcut 5). The sum k1 + 2 k2 + 2 k3 + k4 is
    // formed in rk4_step's order.
    const std::uint32_t n = mean_substeps_ * ticks;
    const Scalar h = span_s / static_cast<Scalar>(n);
    const Scalar half_h = h / Scalar(2);
    const Scalar sixth_h = h / Scalar(6);
    const Scalar stage_step[4] = {Scalar(0), half_h, half_h, h};
    for (std::uint32_t i = 0; i < n; ++i) {
      Mean sum{};
      for (int stage = 0; stage < 4; ++stage) {
        if (i > 0 || stage > 0) {
          k = derivative(stage == 0 ? x : x + stage_step[stage] * k, joint_torque_Nm, u_fes, strength, nullptr);
        }
        sum = stage == 0 ? k : (stage == 3 ? sum + k : sum + Scalar(2) * k);
      }
      x = x + sixth_h * sum;
    }

    covariance_update(s, a, span_s);
    s.z[kTheta] = x.v[0];
    s.z[kOmega] = x.v[1];
    s.z[kAlpha] = x.v[2];
    s.z[kDelta] = x.v[3];
    clamp_to_ranges(s);
  }

  void seed(FastFatigueEstimatorState<Scalar>& s, Scalar fatigue, Scalar activation) const noexcept {
    s.z[kDelta] = Scalar(1) - fatigue;
    s.z[kAlpha] = activation;
    for (int j = 0; j < kStates; ++j) {
      s.p[fast_estimator_detail::packed(kAlpha, j)] = Scalar(0);
      s.p[fast_estimator_detail::packed(kDelta, j)] = Scalar(0);
    }
  }

 private:
  static constexpr int kStates = fast_estimator_detail::kStates;
  static constexpr int kDisturbance = fast_estimator_detail::kDisturbance;
  static constexpr int kTheta = static_cast<int>(estimator_index::theta);
  static constexpr int kOmega = static_cast<int>(estimator_index::omega);
  static constexpr int kAlpha = static_cast<int>(estimator_index::activation);
  static constexpr int kDelta = static_cast<int>(estimator_index::fatigue_deficit);
  static constexpr int kS = static_cast<int>(estimator_index::strength);
  static constexpr int upper(int i, int j) noexcept { return fast_estimator_detail::upper(i, j); }

  [[nodiscard]] int states() const noexcept { return with_disturbance_ ? kStates : kStates - 1; }

  // ⌈dt / kMaxMeanStep_s⌉ (a tick 0.1 % of a step longer than a whole
  // number of steps still takes that number), at least 1. No ceilf: the
  // firmware links no libm for it.
  static std::uint32_t mean_substeps_for(Scalar dt_s) noexcept {
    const auto steps = static_cast<std::uint32_t>(dt_s / Scalar(kMaxMeanStep_s) + Scalar(0.999));
    return steps < 1u ? 1u : steps;
  }

  // The four states RK4 moves (s and d are constant over a span).
  struct Mean {
    Scalar v[4];
    [[gnu::always_inline]] friend Mean operator+(const Mean& a, const Mean& b) noexcept {
      return {{a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2], a.v[3] + b.v[3]}};
    }
    [[gnu::always_inline]] friend Mean operator*(Scalar c, const Mean& a) noexcept {
      return {{c * a.v[0], c * a.v[1], c * a.v[2], c * a.v[3]}};
    }
  };

  // knee_terms (plant.hpp) with fast_math's exp and sin/cos.
  struct Terms {
    KneeTerms<Scalar> k;
    Scalar sin_psi;
    Scalar cos_psi;
  };
  [[nodiscard, gnu::always_inline]] Terms terms(const Mean& x) const noexcept {
    Terms t{};
    t.k.psi_rad = x.v[0] + m_.shank.theta_eq_rad;
    t.k.phi_rad = flexion_rad(m_.shank, x.v[0]);
    t.k.phi_rate_rad_s = -x.v[1];
    t.k.shape_Nm = recruitment_shape_Nm(m_.muscle, t.k.phi_rad);
    t.k.velocity_gain = velocity_gain(m_.muscle, t.k.phi_rate_rad_s);
    t.k.flexion_stop = fast_math::exp(m_.passive.d4 * t.k.phi_rad);
    t.k.extension_stop = fast_math::exp(m_.passive.d6 * t.k.phi_rad);
    const fast_math::SinCos<Scalar> sc = fast_math::sincos(t.k.psi_rad);
    t.sin_psi = sc.sin;
    t.cos_psi = sc.cos;
    return t;
  }

  // terms and rhs at x, out of line: the RK4 stages share one copy of the
  // exp and sin code; `keep` (if not null) receives the terms (shortcut 5).
  [[gnu::noinline]] Mean derivative(const Mean& x, Scalar joint_torque_Nm, Scalar u_fes, Scalar strength,
                                    Terms* keep) const noexcept {
    const Terms t = terms(x);
    if (keep != nullptr) *keep = t;
    return rhs(x, t, joint_torque_Nm, u_fes, strength);
  }

  // FatigueEstimator::rhs for θ, ω, α, δ, in the same order of operations.
  [[nodiscard, gnu::always_inline]] Mean rhs(const Mean& x, const Terms& t, Scalar joint_torque_Nm, Scalar u_fes,
                         Scalar strength) const noexcept {
    const auto& d = m_.passive;
    const Scalar gravity = max_gravity_torque_Nm_ * t.sin_psi;
    const Scalar passive = passive_spring_Nm(d, t.k.phi_rad) + d.d2 * t.k.phi_rate_rad_s + d.d3 * t.k.flexion_stop -
                           d.d5 * t.k.extension_stop;
    const Scalar fes = t.k.shape_Nm * t.k.velocity_gain * x.v[2] * (Scalar(1) - x.v[3]);
    const MuscleRates<Scalar> m = muscle_rates(muscle_, x.v[2], x.v[3], u_fes);
    return {{x.v[1], (joint_torque_Nm + fes * strength - gravity + passive) * inv_inertia_per_kgm2_,
             m.activation_per_s, m.fatigue_deficit_per_s}};
  }

  // A Δt's structural non-zeros (shortcut 2): row ω whole, a01, a22, a32, a33.
  struct Jacobian {
    Scalar a01;
    Scalar a1[kStates];  // row ω: ∂ω̇/∂(θ, ω, α, δ, s, d) · Δt
    Scalar a22, a32, a33;
  };
  [[nodiscard]] Jacobian jacobian(const Mean& x, const Terms& t, Scalar strength, Scalar span_s) const noexcept {
    const auto& d = m_.passive;
    const auto& c = m_.muscle;
    const Scalar alpha = x.v[2];
    const Scalar deficit = x.v[3];
    const Scalar fatigue = Scalar(1) - deficit;
    // knee_torque_partials (plant.hpp) with the shared cos ψ.
    const Scalar dgravity_dtheta = max_gravity_torque_Nm_ * t.cos_psi;
    const Scalar dpassive_dphi = d.d1 + d.d3 * d.d4 * t.k.flexion_stop - d.d5 * d.d6 * t.k.extension_stop;
    const Scalar dshape_dphi = Scalar(2) * c.c2 * t.k.phi_rad + c.c1;
    const Scalar dtheta =
        -dgravity_dtheta - dpassive_dphi - strength * dshape_dphi * t.k.velocity_gain * alpha * fatigue;
    const Scalar domega = -d.d2 - strength * t.k.shape_Nm * c.c3 * alpha * fatigue;
    const Scalar dalpha = strength * t.k.shape_Nm * t.k.velocity_gain * fatigue;
    const Scalar ddeficit = -strength * t.k.shape_Nm * t.k.velocity_gain * alpha;
    const Scalar fes = t.k.shape_Nm * t.k.velocity_gain * alpha * fatigue;
    const MusclePartials<Scalar> dm = muscle_rate_partials(muscle_, alpha, deficit);
    const Scalar inv_j = inv_inertia_per_kgm2_;
    Jacobian a{};
    a.a01 = span_s;
    a.a1[0] = dtheta * inv_j * span_s;
    a.a1[1] = domega * inv_j * span_s;
    a.a1[2] = dalpha * inv_j * span_s;
    a.a1[3] = ddeficit * inv_j * span_s;
    a.a1[4] = fes * inv_j * span_s;
    a.a1[5] = with_disturbance_ ? inv_j * span_s : Scalar(0);
    a.a22 = dm.activation_by_activation * span_s;
    a.a32 = dm.deficit_by_activation * span_s;
    a.a33 = dm.deficit_by_deficit * span_s;
    return a;
  }

  // P ← F P Fᵀ + Q Δt on the upper triangle; F's rows θ, ω dense, α: f22,
  // δ: f32, f33, s and d: identity (shortcut 2; shortcut 3 for column d).
  // Only P'(i, j) with i <= j is formed: for j >= 2 row j of F has at most
  // two entries, so the dense work is G = F P's rows θ and ω and the three
  // entries P'(0..1, 0..1).
  void covariance_update(FastFatigueEstimatorState<Scalar>& s, const Jacobian& a, Scalar span_s) const noexcept {
    const int n = states();
    // H = A Δt / 2, then F = I + A Δt + (A Δt) H entry by entry.
    Scalar h1[kStates];
    for (int j = 0; j < kStates; ++j) h1[j] = a.a1[j] * Scalar(0.5);
    const Scalar h01 = a.a01 * Scalar(0.5);
    const Scalar h22 = a.a22 * Scalar(0.5);
    const Scalar h32 = a.a32 * Scalar(0.5);
    const Scalar h33 = a.a33 * Scalar(0.5);
    Scalar f0[kStates];
    Scalar f1[kStates];
    f0[0] = a.a01 * h1[0] + Scalar(1);
    f0[1] = a.a01 + a.a01 * h1[1];
    for (int j = 2; j < kStates; ++j) f0[j] = a.a01 * h1[j];
    f1[0] = a.a1[0] + a.a1[1] * h1[0];
    f1[1] = a.a1[1] + (a.a1[0] * h01 + a.a1[1] * h1[1]) + Scalar(1);
    f1[2] = a.a1[2] + ((a.a1[1] * h1[2] + a.a1[2] * h22) + a.a1[3] * h32);
    f1[3] = a.a1[3] + (a.a1[1] * h1[3] + a.a1[3] * h33);
    for (int j = 4; j < kStates; ++j) f1[j] = a.a1[j] + a.a1[1] * h1[j];
    const Scalar f22 = a.a22 + a.a22 * h22 + Scalar(1);
    const Scalar f32 = a.a32 + (a.a32 * h22 + a.a33 * h32);
    const Scalar f33 = a.a33 + a.a33 * h33 + Scalar(1);

    // P in full (a local copy: plain strides), then G = F P: rows θ and ω
    // dense, α and δ from F's two sparse rows, s and d P's own rows.
    Scalar p[kStates][kStates];
    for (int i = 0, idx = 0; i < kStates; ++i) {
      for (int j = i; j < kStates; ++j, ++idx) {
        p[i][j] = s.p[idx];
        p[j][i] = s.p[idx];
      }
    }
    Scalar g[kStates][kStates];
    for (int j = 0; j < n; ++j) {
      Scalar s0 = Scalar(0);
      Scalar s1 = Scalar(0);
      for (int k = 0; k < n; ++k) {
        s0 += f0[k] * p[k][j];
        s1 += f1[k] * p[k][j];
      }
      g[0][j] = s0;
      g[1][j] = s1;
      g[2][j] = f22 * p[kAlpha][j];
      g[3][j] = f32 * p[kAlpha][j] + f33 * p[kDelta][j];
      g[4][j] = p[kS][j];
      g[5][j] = p[kDisturbance][j];
    }
    // P'(i, j) = Σ_k G(i, k) F(j, k), i <= j.
    for (int i = 0; i < 2; ++i) {
      for (int j = i; j < 2; ++j) {
        const Scalar* fj = j == 0 ? f0 : f1;
        Scalar v = Scalar(0);
        for (int k = 0; k < n; ++k) v += g[i][k] * fj[k];
        s.p[upper(i, j)] = v;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (i <= kAlpha) s.p[upper(i, kAlpha)] = g[i][kAlpha] * f22;
      if (i <= kDelta) s.p[upper(i, kDelta)] = g[i][kAlpha] * f32 + g[i][kDelta] * f33;
      for (int j = std::max(i, static_cast<int>(kS)); j < n; ++j) s.p[upper(i, j)] = g[i][j];
    }
    // Q Δt: θ has none; δ's fatigue part scales with α̂ at the start.
    const Scalar alpha_start = s.z[kAlpha];
    s.p[upper(kOmega, kOmega)] += omega_q_ * span_s;
    s.p[upper(kAlpha, kAlpha)] += activation_q_ * span_s;
    s.p[upper(kDelta, kDelta)] += recovery_q_ * span_s;
    s.p[upper(kDelta, kDelta)] += fatigue_q_per_activation_ * alpha_start * span_s;
    s.p[upper(kS, kS)] += strength_q_ * span_s;
    if (with_disturbance_) s.p[upper(kDisturbance, kDisturbance)] += disturbance_q_ * span_s;
  }

  // The reference's ranges, and d̂ within ±disturbance_limit_Nm (fatigue_estimator.hpp).
  void clamp_to_ranges(FastFatigueEstimatorState<Scalar>& s) const noexcept {
    s.z[kAlpha] = std::clamp(s.z[kAlpha], Scalar(0), Scalar(1));
    s.z[kDelta] = std::clamp(s.z[kDelta], Scalar(0), muscle_.one_minus_mu_min);
    s.z[kS] = std::clamp(s.z[kS], Scalar(kMinStrengthScale), Scalar(kMaxStrengthScale));
    s.disturbance_Nm = std::clamp(s.disturbance_Nm, -disturbance_limit_Nm_, disturbance_limit_Nm_);
  }

  PlantParams<Scalar> m_;
  MuscleRateConstants<Scalar> muscle_;
  Scalar max_gravity_torque_Nm_;
  Scalar inv_inertia_per_kgm2_;
  Scalar dt_s_;
  std::uint32_t mean_substeps_;
  Scalar r_;
  Scalar omega_q_{};
  Scalar activation_q_{};
  Scalar recovery_q_{};
  Scalar fatigue_q_per_activation_{};
  Scalar strength_q_{};
  Scalar initial_strength_variance_{};
  Scalar disturbance_q_;
  Scalar disturbance_limit_Nm_{};
  bool with_disturbance_;
};

}  // namespace kneectl
