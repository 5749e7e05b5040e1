// A fatigue estimator corrected by the measured knee angle (issue 15): an
// extended Kalman filter over z = [θ rad, ω rad/s, α, δ = 1 − μ, s], where s
// is a strength scale on the recruitment curve of eq 3 (τ_ke = s · (c2 φ² +
// c1 φ + c0)(1 + c3 φ̇) α μ; s = 1 is the model's patient). It runs on the
// controller's own patient model (ControllerConfig::model), predicts with the
// commands actually applied and corrects with θ. docs/model.md section 11
// gives the equations, the tuning of Q and R and what the angle can and
// cannot tell about μ. Fixed-size Eigen, noexcept, no heap: real-time safe.
//
// With controller.estimator.disturbance_noise_Nm_per_sqrt_s > 0 (issue 24)
// the filter carries a sixth state, an unmodelled joint torque d (N·m, a
// random walk) on eq 1's balance. It is kept apart from z: its mean, its
// variance and its covariance with z are separate members of the state, and
// the 5×5 block of P is updated by the very same code as without it, plus
// the terms d adds. So with the density 0 nothing of d is computed and the
// filter is, bit for bit, the 5-state one. docs/model.md section 12 gives
// the block equations and what is observable in which mode.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <type_traits>

#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/parameters.hpp"
#include "kneectl/plant.hpp"
#include "kneectl/rk4.hpp"

// KNEECTL_FATIGUE_ESTIMATOR=0 builds the controller without the estimator
// (its state, its model and its code), for a target whose flash and RAM
// budget has no room for it: HybridController then holds NoFatigueEstimator
// and refuses ControllerConfig::estimator.enabled. The firmware build does
// this (firmware/CMakeLists.txt); the host library keeps it.
#ifndef KNEECTL_FATIGUE_ESTIMATOR
#define KNEECTL_FATIGUE_ESTIMATOR 1
#endif
// KNEECTL_FAST_ESTIMATOR=1 makes the controller hold the firmware-grade form
// (fatigue_estimator_fast.hpp) instead of this reference form. The firmware
// build sets it; the host keeps the reference, its oracle (issue 24).
#ifndef KNEECTL_FAST_ESTIMATOR
#define KNEECTL_FAST_ESTIMATOR 0
#endif

namespace kneectl {

inline constexpr bool kHasFatigueEstimator = KNEECTL_FATIGUE_ESTIMATOR != 0;

namespace estimator_index {
inline constexpr Eigen::Index theta = 0;
inline constexpr Eigen::Index omega = 1;
inline constexpr Eigen::Index activation = 2;
inline constexpr Eigen::Index fatigue_deficit = 3;
inline constexpr Eigen::Index strength = 4;
inline constexpr Eigen::Index size = 5;
}  // namespace estimator_index

// The strength scale is kept inside this window: outside it the patient is
// not the model's in any useful sense, and an unbounded s could trade off
// against μ without limit while the muscle is not observed.
inline constexpr double kMinStrengthScale = 0.1;
inline constexpr double kMaxStrengthScale = 10.0;
// The knee is at rest when the controller starts (a seated, hanging shank);
// this is how sure the filter is of ω = 0 at its first sample (rad/s).
inline constexpr double kInitialOmegaStd_rad_s = 0.05;

// |d̂| is kept within m g l_c, the gravity torque of the shank held
// horizontal (issue 24): a constant bias as large as the shank's whole weight
// is no longer an unmodelled detail the filter can absorb, and an unbounded
// d̂ could trade off against μ̂ and s without limit. The shipped scenarios
// stay far inside it (tired_patient.yaml: |d̂| <= 0.03 N·m; the bound is
// 4.23 kg · 10 m/s² · 0.37 m = 15.65 N·m). Its size, whatever sign the model's
// l_c or g has; ControllerConfig::validate() refuses the disturbance state
// with a model whose m g l_c is 0 (no bound).
template <typename Scalar>
[[nodiscard]] constexpr Scalar disturbance_limit_Nm(const PlantParams<Scalar>& model) noexcept {
  const Scalar m_g_lc = max_gravity_torque_Nm(model.shank);
  return m_g_lc < Scalar(0) ? -m_g_lc : m_g_lc;
}

// Tuning of the filter (Q and R; docs/model.md section 11 says why these
// values). Noise densities are for continuous white noise: over a tick of
// dt seconds a state with density q gains variance q² dt.
template <typename Scalar>
struct FatigueEstimatorConfig {
  bool enabled = false;  // controller.fatigue_source: estimator
  Scalar angle_noise_rad = Scalar(0.1 * std::numbers::pi / 180.0);  // R = σ²; σ of the measured angle
  Scalar torque_noise_Nm_sqrt_s = Scalar(0.5);       // unmodelled joint torque (gravity, passive, motor)
  Scalar activation_noise_per_sqrt_s = Scalar(0.01);  // eq 6's error (T_a, the stimulator's recruitment)
  // Eq 5's error: its fatigue term is driven by α, so the variance that
  // term adds is taken proportional to α (this density at α = 1); the
  // recovery term's is added at any α.
  Scalar fatigue_noise_per_sqrt_s = Scalar(0.14);
  Scalar recovery_noise_per_sqrt_s = Scalar(0.006);
  Scalar strength_noise_per_sqrt_s = Scalar(1e-4);   // slow drift of the patient's strength
  Scalar initial_strength_std = Scalar(0.3);         // σ of s at the start (s = 1 ± 30 %)
  // A torque disturbance on the joint (an unmodelled bias: an orthosis
  // heavier than modelled, a cable, spasticity) as a random walk of this
  // density; 0 leaves it out of the filter (issue 24, docs/model.md 11).
  Scalar disturbance_noise_Nm_per_sqrt_s = Scalar(0);

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::positive_finite(angle_noise_rad)) return {"angle_noise_rad", "a finite number > 0"};
    const auto non_negative = [](Scalar v) { return detail::finite(v) && v >= Scalar(0); };
    if (!non_negative(torque_noise_Nm_sqrt_s)) return {"torque_noise_Nm_sqrt_s", "a finite number >= 0"};
    if (!non_negative(activation_noise_per_sqrt_s)) return {"activation_noise_per_sqrt_s", "a finite number >= 0"};
    if (!non_negative(fatigue_noise_per_sqrt_s)) return {"fatigue_noise_per_sqrt_s", "a finite number >= 0"};
    if (!non_negative(recovery_noise_per_sqrt_s)) return {"recovery_noise_per_sqrt_s", "a finite number >= 0"};
    if (!non_negative(strength_noise_per_sqrt_s)) return {"strength_noise_per_sqrt_s", "a finite number >= 0"};
    if (!non_negative(initial_strength_std)) return {"initial_strength_std", "a finite number >= 0"};
    if (!non_negative(disturbance_noise_Nm_per_sqrt_s)) {
      return {"disturbance_noise_Nm_per_sqrt_s", "a finite number >= 0"};
    }
    return {};
  }
};

// Run state: the estimate and its covariance (row-major), plain arrays so the
// controller state stays trivially copyable. Part of ControllerState.
template <typename Scalar>
struct FatigueEstimatorState {
  Scalar z[estimator_index::size] = {Scalar(0), Scalar(0), Scalar(0), Scalar(0), Scalar(1)};
  Scalar p[estimator_index::size * estimator_index::size]{};
  bool started = false;  // θ and ω are set from the first finite sample
  // The disturbance state (used only with a density > 0): d̂ (N·m), its
  // variance, and its covariance with z (P's sixth column, above the
  // diagonal).
  Scalar disturbance_Nm = Scalar(0);
  Scalar p_dd = Scalar(0);
  Scalar p_zd[estimator_index::size]{};

  [[nodiscard]] constexpr Scalar fatigue() const noexcept { return Scalar(1) - z[estimator_index::fatigue_deficit]; }
  [[nodiscard]] constexpr Scalar activation() const noexcept { return z[estimator_index::activation]; }
  [[nodiscard]] constexpr Scalar strength() const noexcept { return z[estimator_index::strength]; }
  [[nodiscard]] Scalar variance(Eigen::Index i) const noexcept { return p[i * estimator_index::size + i]; }
  // σ of μ̂ (= σ of δ̂).
  [[nodiscard]] Scalar fatigue_std() const noexcept {
    return std::sqrt(std::max(variance(estimator_index::fatigue_deficit), Scalar(0)));
  }
  [[nodiscard]] Scalar strength_std() const noexcept {
    return std::sqrt(std::max(variance(estimator_index::strength), Scalar(0)));
  }
  [[nodiscard]] constexpr Scalar disturbance() const noexcept { return disturbance_Nm; }
  // Every number of the estimate and the covariance is finite.
  [[nodiscard]] bool finite() const noexcept {
    bool ok = true;
    for (const Scalar v : z) ok = ok && std::isfinite(v);
    for (const Scalar v : p) ok = ok && std::isfinite(v);
    for (const Scalar v : p_zd) ok = ok && std::isfinite(v);
    return ok && std::isfinite(disturbance_Nm) && std::isfinite(p_dd);
  }
};

template <typename Scalar>
class FatigueEstimator {
 public:
  using Vector = Eigen::Matrix<Scalar, estimator_index::size, 1>;
  using Matrix = Eigen::Matrix<Scalar, estimator_index::size, estimator_index::size, Eigen::RowMajor>;

  // Precondition: model and config validated, dt_s > 0, substeps >= 1.
  FatigueEstimator(const PlantParams<Scalar>& model, const FatigueEstimatorConfig<Scalar>& config, Scalar dt_s,
                   std::uint32_t substeps) noexcept
      : m_(model),
        muscle_(MuscleRateConstants<Scalar>::from(model.muscle.dynamics)),
        max_gravity_torque_Nm_(max_gravity_torque_Nm(model.shank)),
        inv_inertia_per_kgm2_(Scalar(1) / model.shank.inertia_kgm2),
        dt_s_(dt_s),
        substeps_(substeps),
        r_(config.angle_noise_rad * config.angle_noise_rad),
        disturbance_q_(config.disturbance_noise_Nm_per_sqrt_s * config.disturbance_noise_Nm_per_sqrt_s),
        disturbance_limit_Nm_(disturbance_limit_Nm(model)),
        with_disturbance_(config.disturbance_noise_Nm_per_sqrt_s > Scalar(0)) {
    const Scalar torque_noise = config.torque_noise_Nm_sqrt_s * inv_inertia_per_kgm2_;
    q_[estimator_index::theta] = Scalar(0);
    q_[estimator_index::omega] = torque_noise * torque_noise;
    q_[estimator_index::activation] = config.activation_noise_per_sqrt_s * config.activation_noise_per_sqrt_s;
    q_[estimator_index::fatigue_deficit] = config.recovery_noise_per_sqrt_s * config.recovery_noise_per_sqrt_s;
    fatigue_q_per_activation_ = config.fatigue_noise_per_sqrt_s * config.fatigue_noise_per_sqrt_s;
    q_[estimator_index::strength] = config.strength_noise_per_sqrt_s * config.strength_noise_per_sqrt_s;
    initial_strength_variance_ = config.initial_strength_std * config.initial_strength_std;
  }

  // Whether the filter carries the disturbance state d.
  [[nodiscard]] bool with_disturbance() const noexcept { return with_disturbance_; }

  // A fresh, resting muscle of the model's strength (α = 0, μ = 1 known, s
  // uncertain); θ and ω come with the first sample.
  void reset(FatigueEstimatorState<Scalar>& s) const noexcept {
    s = FatigueEstimatorState<Scalar>{};
    matrix(s).setZero();
    matrix(s)(estimator_index::strength, estimator_index::strength) = initial_strength_variance_;
  }

  // Measurement update with the sampled angle (rad); a non-finite sample is
  // not used. Joseph form, so rounding cannot make P lose symmetry or
  // positive definiteness; then the estimate is kept inside the states'
  // physical ranges.
  void correct(FatigueEstimatorState<Scalar>& s, Scalar theta_rad) const noexcept {
    if (!std::isfinite(theta_rad)) return;
    Eigen::Map<Vector> z(s.z);
    Eigen::Map<Matrix> p(s.p);
    if (!s.started) {
      s.started = true;
      z[estimator_index::theta] = theta_rad;
      z[estimator_index::omega] = Scalar(0);
      p.row(estimator_index::theta).setZero();
      p.col(estimator_index::theta).setZero();
      p.row(estimator_index::omega).setZero();
      p.col(estimator_index::omega).setZero();
      p(estimator_index::theta, estimator_index::theta) = r_;
      p(estimator_index::omega, estimator_index::omega) = Scalar(kInitialOmegaStd_rad_s * kInitialOmegaStd_rad_s);
      s.p_zd[estimator_index::theta] = Scalar(0);
      s.p_zd[estimator_index::omega] = Scalar(0);
      return;
    }
    // H = [1 0 0 0 0]: S = P00 + R, K = P e0 / S.
    const Scalar innovation = theta_rad - z[estimator_index::theta];
    const Scalar inv_s = Scalar(1) / (p(0, 0) + r_);
    const Vector k = p.col(0) * inv_s;
    if (with_disturbance_) {
      correct_disturbance(s, k, inv_s, innovation);
      s.disturbance_Nm = std::clamp(s.disturbance_Nm, -disturbance_limit_Nm_, disturbance_limit_Nm_);
    }
    z += k * innovation;
    // Joseph: P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ. With M = (I − K H) P =
    // P − K P.row(0): P ← M − (M e0) Kᵀ + R K Kᵀ.
    const Matrix m = p - k * p.row(0);
    p = m - m.col(0) * k.transpose() + (r_ * k) * k.transpose();
    symmetrise(p);
    clamp_to_ranges(z);
  }

  // Time update over `ticks` control periods with the applied motor torque
  // (N·m) and stimulation u held: the mean by RK4 over the model (the
  // plant's substeps per tick), the covariance by F P Fᵀ + Q with F the
  // second-order expansion of exp(A Δt), A the Jacobian at the start.
  void predict(FatigueEstimatorState<Scalar>& s, Scalar motor_torque_Nm, Scalar u_fes,
               std::uint32_t ticks = 1) const noexcept {
    Eigen::Map<Vector> z(s.z);
    Eigen::Map<Matrix> p(s.p);
    const Scalar span_s = ticks == 1 ? dt_s_ : dt_s_ * static_cast<Scalar>(ticks);
    const Matrix a = jacobian(z) * span_s;
    Matrix f = a * Scalar(0.5);
    f = a + a * f;
    f.diagonal().array() += Scalar(1);
    const Vector start = z;
    const Scalar fatigue_q = fatigue_q_per_activation_ * z[estimator_index::activation];
    // d is a random walk: its mean is held over the span, so it is one more
    // torque on the joint, like the motor's.
    const Scalar joint_torque_Nm = with_disturbance_ ? motor_torque_Nm + s.disturbance_Nm : motor_torque_Nm;
    z = rk4_integrate(start, span_s, substeps_ * ticks, [this, joint_torque_Nm, u_fes](const Vector& x) noexcept {
      return rhs(x, joint_torque_Nm, u_fes);
    });
    const Matrix fp = f * p;
    p = fp * f.transpose();
    if (with_disturbance_) p += predict_disturbance(s, a, f, span_s);
    for (Eigen::Index i = 0; i < estimator_index::size; ++i) p(i, i) += q_[i] * span_s;
    p(estimator_index::fatigue_deficit, estimator_index::fatigue_deficit) += fatigue_q * span_s;
    symmetrise(p);
    clamp_to_ranges(z);
  }

  // dz/dt under held inputs: eqs 1, 5, 6 of the model (plant.hpp's
  // torques) with s on eq 3, so that with s = 1 it is the plant's
  // right-hand side to rounding.
  [[nodiscard]] Vector rhs(const Vector& z, Scalar motor_torque_Nm, Scalar u_fes) const noexcept {
    const TorqueBreakdown<Scalar> t = torques(z, terms(z));
    const MuscleRates<Scalar> m =
        muscle_rates(muscle_, z[estimator_index::activation], z[estimator_index::fatigue_deficit], u_fes);
    Vector dz;
    dz << z[estimator_index::omega],
        (motor_torque_Nm + t.fes_Nm * z[estimator_index::strength] - t.gravity_Nm + t.passive_Nm) *
            inv_inertia_per_kgm2_,
        m.activation_per_s, m.fatigue_deficit_per_s, Scalar(0);
    return dz;
  }

  // ∂(dz/dt)/∂z, analytic: the plant's Jacobian (plant.hpp) at strength s,
  // with the s column added.
  [[nodiscard]] Matrix jacobian(const Vector& z) const noexcept {
    const KneeTerms<Scalar> k = terms(z);
    const Scalar alpha = z[estimator_index::activation];
    const Scalar deficit = z[estimator_index::fatigue_deficit];
    const Scalar fatigue = Scalar(1) - deficit;
    const TorquePartials<Scalar> dtau =
        knee_torque_partials(m_, max_gravity_torque_Nm_, k, alpha, fatigue, z[estimator_index::strength]);
    const MusclePartials<Scalar> dm = muscle_rate_partials(muscle_, alpha, deficit);
    const Scalar inv_j = inv_inertia_per_kgm2_;
    Matrix a = Matrix::Zero();
    a(0, 1) = Scalar(1);
    a(1, 0) = dtau.theta * inv_j;
    a(1, 1) = dtau.omega * inv_j;
    a(1, 2) = dtau.activation * inv_j;
    a(1, 3) = dtau.fatigue_deficit * inv_j;
    a(1, 4) = torques(z, k).fes_Nm * inv_j;
    a(2, 2) = dm.activation_by_activation;
    a(3, 2) = dm.deficit_by_activation;
    a(3, 3) = dm.deficit_by_deficit;
    return a;
  }

  // μ̂ and α̂ set from outside (a resumed session), taken as known.
  void seed(FatigueEstimatorState<Scalar>& s, Scalar fatigue, Scalar activation) const noexcept {
    s.z[estimator_index::fatigue_deficit] = Scalar(1) - fatigue;
    s.z[estimator_index::activation] = activation;
    for (const Eigen::Index i : {estimator_index::activation, estimator_index::fatigue_deficit}) {
      matrix(s).row(i).setZero();
      matrix(s).col(i).setZero();
      s.p_zd[i] = Scalar(0);
    }
  }

  static Eigen::Map<Matrix> matrix(FatigueEstimatorState<Scalar>& s) noexcept { return Eigen::Map<Matrix>(s.p); }
  static Eigen::Map<const Matrix> matrix(const FatigueEstimatorState<Scalar>& s) noexcept {
    return Eigen::Map<const Matrix>(s.p);
  }

 private:
  // The disturbance's share of the correction, before z and the 5×5 block
  // of P take theirs (it reads the prior P). With H = e0 of the six states,
  // K's sixth entry is k_d = P_d0 / S, and the Joseph form's blocks are, for
  // the cross column c = P_zd and its prior c0 = P_d0 = c[0]:
  //   M_zd = c − k c0,  M_dz = cᵀ − k_d P.row(0),  M_dd = p_dd − k_d c0;
  //   c ← M_zd − M.col(0) k_d + R k k_d  (and its mirror, averaged);
  //   p_dd ← M_dd − M_d0 k_d + R k_d².
  void correct_disturbance(FatigueEstimatorState<Scalar>& s, const Vector& k, Scalar inv_s,
                           Scalar innovation) const noexcept {
    const Eigen::Map<const Matrix> p(s.p);
    const Scalar c0 = s.p_zd[0];
    const Scalar k_d = c0 * inv_s;
    s.disturbance_Nm += k_d * innovation;
    const Scalar m_d0 = c0 - k_d * p(0, 0);
    Scalar c_new[estimator_index::size];
    for (Eigen::Index i = 0; i < estimator_index::size; ++i) {
      const Scalar m_i0 = p(i, 0) - k[i] * p(0, 0);                   // M(i, 0)
      const Scalar upper = (s.p_zd[i] - k[i] * c0) - m_i0 * k_d + r_ * k[i] * k_d;  // P(i, d)
      const Scalar lower = (s.p_zd[i] - k_d * p(0, i)) - m_d0 * k[i] + r_ * k_d * k[i];  // P(d, i)
      c_new[i] = Scalar(0.5) * (upper + lower);
    }
    s.p_dd = (s.p_dd - k_d * c0) - m_d0 * k_d + r_ * k_d * k_d;
    for (Eigen::Index i = 0; i < estimator_index::size; ++i) s.p_zd[i] = c_new[i];
  }

  // The disturbance's share of the time update, before P's 5×5 block takes
  // F P Fᵀ (it reads the prior P). The augmented Jacobian is [A b; 0 0] with
  // b = e1/J (d enters ω̇ as the motor torque does), so its second-order
  // exp over Δt is [F g; 0 1] with g = (I + A Δt/2) b Δt, and
  //   P ← F P Fᵀ + F c gᵀ + g cᵀ Fᵀ + p_dd g gᵀ  (the 5×5 block: this
  //        returns the three added terms, the caller does F P Fᵀ),
  //   c ← F c + p_dd g,   p_dd ← p_dd + q_d Δt.
  // `a` is A Δt, `f` is F; reads the prior c and p_dd only.
  [[nodiscard]] Matrix predict_disturbance(FatigueEstimatorState<Scalar>& s, const Matrix& a, const Matrix& f,
                                           Scalar span_s) const noexcept {
    Eigen::Map<Vector> c(s.p_zd);
    const Scalar b_dt = inv_inertia_per_kgm2_ * span_s;
    // g = (I + A Δt/2) e1 b Δt: A's column 1 is the only one that matters.
    Vector g = a.col(estimator_index::omega) * (Scalar(0.5) * b_dt);
    g[estimator_index::omega] += b_dt;
    const Vector fc = f * c;
    const Vector pg = s.p_dd * g;
    const Matrix added = fc * g.transpose() + g * fc.transpose() + pg * g.transpose();
    c = fc + pg;
    s.p_dd += disturbance_q_ * span_s;
    return added;
  }

  [[nodiscard]] KneeTerms<Scalar> terms(const Vector& z) const noexcept {
    return knee_terms(m_, z[estimator_index::theta], z[estimator_index::omega]);
  }
  // The torques of eq 1 at z, the muscle's at s = 1.
  [[nodiscard]] TorqueBreakdown<Scalar> torques(const Vector& z, const KneeTerms<Scalar>& k) const noexcept {
    return knee_torques(m_, max_gravity_torque_Nm_, k, z[estimator_index::activation],
                        Scalar(1) - z[estimator_index::fatigue_deficit]);
  }

  static void symmetrise(Eigen::Map<Matrix>& p) noexcept {
    for (Eigen::Index i = 0; i < estimator_index::size; ++i) {
      for (Eigen::Index j = i + 1; j < estimator_index::size; ++j) {
        const Scalar mean = Scalar(0.5) * (p(i, j) + p(j, i));
        p(i, j) = mean;
        p(j, i) = mean;
      }
    }
  }

  // α in [0, 1], δ in [0, 1 − μ_min], s in [kMinStrengthScale, kMaxStrengthScale].
  // std::clamp keeps a NaN a NaN only if it is the value: it is, so a NaN
  // still reaches the supervisor.
  void clamp_to_ranges(Eigen::Map<Vector>& z) const noexcept {
    z[estimator_index::activation] = std::clamp(z[estimator_index::activation], Scalar(0), Scalar(1));
    z[estimator_index::fatigue_deficit] =
        std::clamp(z[estimator_index::fatigue_deficit], Scalar(0), muscle_.one_minus_mu_min);
    z[estimator_index::strength] =
        std::clamp(z[estimator_index::strength], Scalar(kMinStrengthScale), Scalar(kMaxStrengthScale));
  }

  PlantParams<Scalar> m_;
  MuscleRateConstants<Scalar> muscle_;
  Scalar max_gravity_torque_Nm_;
  Scalar inv_inertia_per_kgm2_;
  Scalar dt_s_;
  std::uint32_t substeps_;
  Scalar r_;
  Scalar q_[estimator_index::size]{};
  Scalar initial_strength_variance_{};
  Scalar fatigue_q_per_activation_{};
  Scalar disturbance_q_;
  Scalar disturbance_limit_Nm_;
  bool with_disturbance_;
};

// What HybridController holds with KNEECTL_FATIGUE_ESTIMATOR=0: no state,
// no model, no code; never used, since validate() refuses the estimator.
template <typename Scalar>
struct NoFatigueEstimatorState {
  [[nodiscard]] constexpr Scalar fatigue() const noexcept { return Scalar(1); }
  [[nodiscard]] constexpr Scalar activation() const noexcept { return Scalar(0); }
  [[nodiscard]] constexpr Scalar strength() const noexcept { return Scalar(1); }
  [[nodiscard]] constexpr Scalar fatigue_std() const noexcept { return Scalar(0); }
  [[nodiscard]] constexpr Scalar strength_std() const noexcept { return Scalar(0); }
  [[nodiscard]] constexpr Scalar disturbance() const noexcept { return Scalar(0); }
  [[nodiscard]] constexpr bool finite() const noexcept { return true; }
};
template <typename Scalar>
struct NoFatigueEstimator {
  constexpr NoFatigueEstimator(const PlantParams<Scalar>&, const FatigueEstimatorConfig<Scalar>&, Scalar,
                               std::uint32_t) noexcept {}
  [[nodiscard]] constexpr bool with_disturbance() const noexcept { return false; }
  constexpr void reset(NoFatigueEstimatorState<Scalar>&) const noexcept {}
  constexpr void correct(NoFatigueEstimatorState<Scalar>&, Scalar) const noexcept {}
  constexpr void predict(NoFatigueEstimatorState<Scalar>&, Scalar, Scalar, std::uint32_t = 1) const noexcept {}
  constexpr void seed(NoFatigueEstimatorState<Scalar>&, Scalar, Scalar) const noexcept {}
};

template <typename Scalar>
struct FastFatigueEstimatorState;  // fatigue_estimator_fast.hpp
template <typename Scalar>
class FastFatigueEstimator;

inline constexpr bool kFastFatigueEstimator = KNEECTL_FAST_ESTIMATOR != 0;
template <typename Scalar>
using EstimatorStateOf = std::conditional_t<
    kHasFatigueEstimator,
    std::conditional_t<kFastFatigueEstimator, FastFatigueEstimatorState<Scalar>, FatigueEstimatorState<Scalar>>,
    NoFatigueEstimatorState<Scalar>>;
template <typename Scalar>
using EstimatorOf = std::conditional_t<
    kHasFatigueEstimator,
    std::conditional_t<kFastFatigueEstimator, FastFatigueEstimator<Scalar>, FatigueEstimator<Scalar>>,
    NoFatigueEstimator<Scalar>>;

}  // namespace kneectl

#if KNEECTL_FAST_ESTIMATOR
#include "kneectl/fatigue_estimator_fast.hpp"
#endif
