// The knee model (spec §3): shank pendulum driven by a motor and by the
// stimulated quadriceps. Its torques (eqs 1–3) and their Jacobian are written
// once, here, as free functions of the parameters: the simulated plant
// (KneePlant, simulation only), the controller's fatigue estimator
// (fatigue_estimator.hpp) and the hand-over's model (handover.hpp) all call
// them, so the three cannot drift apart. Each is written in one order of
// operations that every caller shares (the answer files depend on it; the
// build uses -ffp-contract=off). Stateless: the caller owns the state vector.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>

#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/parameters.hpp"

namespace kneectl {

// Plant state x = [θ rad, ω rad/s, α, δ = 1 − μ]. Fatigue is stored as its
// deficit for float accuracy (see muscle_dynamics.hpp); use fatigue_of().
template <typename Scalar>
using PlantState = Eigen::Matrix<Scalar, 4, 1>;
template <typename Scalar>
using PlantJacobian = Eigen::Matrix<Scalar, 4, 4>;

namespace state_index {
inline constexpr Eigen::Index theta = 0;
inline constexpr Eigen::Index omega = 1;
inline constexpr Eigen::Index activation = 2;
inline constexpr Eigen::Index fatigue_deficit = 3;
}  // namespace state_index

template <typename Scalar>
[[nodiscard]] inline PlantState<Scalar> make_plant_state(Scalar theta_rad, Scalar omega_rad_s, Scalar activation,
                                                         Scalar fatigue) noexcept {
  PlantState<Scalar> x;
  x << theta_rad, omega_rad_s, activation, Scalar(1) - fatigue;
  return x;
}

template <typename Scalar>
[[nodiscard]] inline Scalar fatigue_of(const PlantState<Scalar>& x) noexcept {
  return Scalar(1) - x[state_index::fatigue_deficit];
}

// Commands held over one tick (zero-order hold).
template <typename Scalar>
struct PlantInput {
  Scalar motor_torque_Nm = Scalar(0);
  Scalar u_fes = Scalar(0);  // stimulation level in [0, 1]
};

// Anatomical flexion φ = π/2 − (θ + θ_eq) (spec §2). π/2 as Scalar(π/2)
// (the same bits as pi_v<Scalar>/2 for float and double) so that a
// non-floating Scalar works too (ceres::Jet, knee_fit).
template <typename Scalar>
[[nodiscard]] inline Scalar flexion_rad(const ShankParams<Scalar>& shank, Scalar theta_rad) noexcept {
  return Scalar(std::numbers::pi / 2) - (theta_rad + shank.theta_eq_rad);
}

// m g l_c: the gravity torque of the shank held horizontal.
template <typename Scalar>
[[nodiscard]] constexpr Scalar max_gravity_torque_Nm(const ShankParams<Scalar>& shank) noexcept {
  return shank.mass_kg * shank.gravity_mps2 * shank.com_distance_m;
}

// Eq 3's recruitment shape c2 φ² + c1 φ + c0 (N·m of a fully active, fresh muscle at rest).
template <typename Scalar>
[[nodiscard]] inline Scalar recruitment_shape_Nm(const MuscleParams<Scalar>& c, Scalar phi_rad) noexcept {
  return c.c2 * phi_rad * phi_rad + c.c1 * phi_rad + c.c0;
}

// Eq 3's force–velocity factor 1 + c3 φ̇.
template <typename Scalar>
[[nodiscard]] inline Scalar velocity_gain(const MuscleParams<Scalar>& c, Scalar phi_rate_rad_s) noexcept {
  return Scalar(1) + c.c3 * phi_rate_rad_s;
}

// The spring of eq 2, d1 (φ − φ0): τ_p without damping and end stops.
template <typename Scalar>
[[nodiscard]] inline Scalar passive_spring_Nm(const PassiveParams<Scalar>& d, Scalar phi_rad) noexcept {
  return d.d1 * (phi_rad - d.phi0_rad);
}

// What the torques and their Jacobian share at one (θ, ω): the angles, eq
// 3's shape and velocity factor, and eq 2's two end-stop exponentials.
template <typename Scalar>
struct KneeTerms {
  Scalar psi_rad;          // ψ = θ + θ_eq
  Scalar phi_rad;          // φ
  Scalar phi_rate_rad_s;   // φ̇ = −ω
  Scalar shape_Nm;         // c2 φ² + c1 φ + c0
  Scalar velocity_gain;    // 1 + c3 φ̇
  Scalar flexion_stop;     // e^(d4 φ)
  Scalar extension_stop;   // e^(d6 φ)
};

template <typename Scalar>
[[nodiscard]] inline KneeTerms<Scalar> knee_terms(const PlantParams<Scalar>& p, Scalar theta_rad,
                                                  Scalar omega_rad_s) noexcept {
  using std::exp;  // found by ADL for other scalars (ceres::Jet in knee_fit)
  KneeTerms<Scalar> t{};
  t.psi_rad = theta_rad + p.shank.theta_eq_rad;
  t.phi_rad = flexion_rad(p.shank, theta_rad);
  t.phi_rate_rad_s = -omega_rad_s;
  t.shape_Nm = recruitment_shape_Nm(p.muscle, t.phi_rad);
  t.velocity_gain = velocity_gain(p.muscle, t.phi_rate_rad_s);
  t.flexion_stop = exp(p.passive.d4 * t.phi_rad);
  t.extension_stop = exp(p.passive.d6 * t.phi_rad);
  return t;
}

// The torques of eq 1 at one state, each with the sign it enters J ω̇ with
// except gravity, which enters with a minus (J ω̇ = τ_m + τ_ke − G + τ_p).
template <typename Scalar>
struct TorqueBreakdown {
  Scalar gravity_Nm;  // G = m g l_c sin ψ, lowers the shank when positive
  Scalar passive_Nm;  // τ_p
  Scalar fes_Nm;      // τ_ke
};

// Eqs 1–3 at activation α and fatigue μ; `max_gravity_Nm` is m g l_c.
template <typename Scalar>
[[nodiscard]] inline TorqueBreakdown<Scalar> knee_torques(const PlantParams<Scalar>& p, Scalar max_gravity_Nm,
                                                          const KneeTerms<Scalar>& t, Scalar activation,
                                                          Scalar fatigue) noexcept {
  using std::sin;
  const auto& d = p.passive;
  const Scalar gravity = max_gravity_Nm * sin(t.psi_rad);
  const Scalar passive = passive_spring_Nm(d, t.phi_rad) + d.d2 * t.phi_rate_rad_s + d.d3 * t.flexion_stop -
                         d.d5 * t.extension_stop;
  const Scalar fes = t.shape_Nm * t.velocity_gain * activation * fatigue;
  return {gravity, passive, fes};
}

// ∂/∂(θ, ω, α, δ) of the net joint torque τ_m + s τ_ke − G + τ_p (N·m per
// unit), where s scales eq 3 (the estimator's strength; 1 for the plant,
// which multiplies exactly). dφ/dθ = −1, dφ̇/dω = −1 and dμ/dδ = −1.
template <typename Scalar>
struct TorquePartials {
  Scalar theta, omega, activation, fatigue_deficit;
};

template <typename Scalar>
[[nodiscard]] inline TorquePartials<Scalar> knee_torque_partials(const PlantParams<Scalar>& p, Scalar max_gravity_Nm,
                                                                 const KneeTerms<Scalar>& t, Scalar activation,
                                                                 Scalar fatigue, Scalar strength) noexcept {
  using std::cos;
  const auto& d = p.passive;
  const auto& c = p.muscle;
  const Scalar dgravity_dtheta = max_gravity_Nm * cos(t.psi_rad);
  const Scalar dpassive_dphi = d.d1 + d.d3 * d.d4 * t.flexion_stop - d.d5 * d.d6 * t.extension_stop;
  const Scalar dshape_dphi = Scalar(2) * c.c2 * t.phi_rad + c.c1;
  TorquePartials<Scalar> j{};
  j.theta = -dgravity_dtheta - dpassive_dphi - strength * dshape_dphi * t.velocity_gain * activation * fatigue;
  j.omega = -d.d2 - strength * t.shape_Nm * c.c3 * activation * fatigue;
  j.activation = strength * t.shape_Nm * t.velocity_gain * fatigue;
  j.fatigue_deficit = -strength * t.shape_Nm * t.velocity_gain * activation;
  return j;
}

template <typename Scalar>
class KneePlant {
 public:
  using State = PlantState<Scalar>;
  using Input = PlantInput<Scalar>;

  constexpr explicit KneePlant(const PlantParams<Scalar>& params) noexcept
      : p_(params),
        muscle_(MuscleRateConstants<Scalar>::from(params.muscle.dynamics)),
        max_gravity_torque_Nm_(max_gravity_torque_Nm(params.shank)),
        inv_inertia_per_kgm2_(Scalar(1) / params.shank.inertia_kgm2) {}

  [[nodiscard]] constexpr const PlantParams<Scalar>& params() const noexcept { return p_; }

  // Anatomical flexion φ (spec §2).
  [[nodiscard]] Scalar flexion_rad(Scalar theta_rad) const noexcept { return kneectl::flexion_rad(p_.shank, theta_rad); }

  [[nodiscard]] TorqueBreakdown<Scalar> torques(const State& x) const noexcept {
    const KneeTerms<Scalar> t = knee_terms(p_, x[state_index::theta], x[state_index::omega]);
    return knee_torques(p_, max_gravity_torque_Nm_, t, x[state_index::activation],
                        Scalar(1) - x[state_index::fatigue_deficit]);
  }

  // dx/dt for inputs held at `u` (eqs 1, 5, 6).
  [[nodiscard]] State derivative(const State& x, const Input& u) const noexcept {
    const TorqueBreakdown<Scalar> tq = torques(x);
    const MuscleRates<Scalar> m =
        muscle_rates(muscle_, x[state_index::activation], x[state_index::fatigue_deficit], u.u_fes);
    State dx;
    dx << x[state_index::omega],
        (u.motor_torque_Nm + tq.fes_Nm - tq.gravity_Nm + tq.passive_Nm) * inv_inertia_per_kgm2_,
        m.activation_per_s, m.fatigue_deficit_per_s;
    return dx;
  }

  // ∂(dx/dt)/∂x, analytic, for implicit integrators and linearisation.
  [[nodiscard]] PlantJacobian<Scalar> jacobian(const State& x, const Input& u) const noexcept {
    const Scalar one(1);
    const Scalar alpha = x[state_index::activation];
    const Scalar deficit = x[state_index::fatigue_deficit];
    const KneeTerms<Scalar> t = knee_terms(p_, x[state_index::theta], x[state_index::omega]);
    const TorquePartials<Scalar> dtau = knee_torque_partials(p_, max_gravity_torque_Nm_, t, alpha, one - deficit, one);
    const MusclePartials<Scalar> dm = muscle_rate_partials(muscle_, alpha, deficit);
    const Scalar inv_j = inv_inertia_per_kgm2_;
    PlantJacobian<Scalar> jac = PlantJacobian<Scalar>::Zero();
    jac(0, 1) = one;
    jac(1, 0) = dtau.theta * inv_j;
    jac(1, 1) = dtau.omega * inv_j;
    jac(1, 2) = dtau.activation * inv_j;
    jac(1, 3) = dtau.fatigue_deficit * inv_j;
    jac(2, 2) = dm.activation_by_activation;
    jac(3, 2) = dm.deficit_by_activation;
    jac(3, 3) = dm.deficit_by_deficit;
    static_cast<void>(u);  // inputs enter affinely; they do not change ∂f/∂x
    return jac;
  }

 private:
  PlantParams<Scalar> p_;
  // Derived once from p_ (the divisions and products the right-hand side would repeat).
  MuscleRateConstants<Scalar> muscle_;
  Scalar max_gravity_torque_Nm_;  // m g l_c
  Scalar inv_inertia_per_kgm2_;   // 1 / J
};

}  // namespace kneectl
