// The simulated knee (spec §3): shank pendulum driven by a motor and by the
// stimulated quadriceps. Only simulation code uses it; the controller never
// reads plant internals. Stateless: the caller owns the state vector.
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

// The torques of eq 1 at one state, each with the sign it enters J ω̇ with
// except gravity, which enters with a minus (J ω̇ = τ_m + τ_ke − G + τ_p).
template <typename Scalar>
struct TorqueBreakdown {
  Scalar gravity_Nm;  // G = m g l_c sin ψ, lowers the shank when positive
  Scalar passive_Nm;  // τ_p
  Scalar fes_Nm;      // τ_ke
};

template <typename Scalar>
class KneePlant {
 public:
  using State = PlantState<Scalar>;
  using Input = PlantInput<Scalar>;

  constexpr explicit KneePlant(const PlantParams<Scalar>& params) noexcept
      : p_(params),
        muscle_(MuscleRateConstants<Scalar>::from(params.muscle.dynamics)),
        max_gravity_torque_Nm_(params.shank.mass_kg * params.shank.gravity_mps2 * params.shank.com_distance_m),
        inv_inertia_per_kgm2_(Scalar(1) / params.shank.inertia_kgm2) {}

  [[nodiscard]] constexpr const PlantParams<Scalar>& params() const noexcept { return p_; }

  // Anatomical flexion φ = π/2 − (θ + θ_eq) (spec §2).
  [[nodiscard]] Scalar flexion_rad(Scalar theta_rad) const noexcept {
    // π/2 as Scalar(π/2) (the same bits as pi_v<Scalar>/2 for float and
    // double) so that a non-floating Scalar works too (ceres::Jet, knee_fit).
    return Scalar(std::numbers::pi / 2) - (theta_rad + p_.shank.theta_eq_rad);
  }

  [[nodiscard]] TorqueBreakdown<Scalar> torques(const State& x) const noexcept {
    using std::exp;  // found by ADL for other scalars (ceres::Jet in knee_fit)
    using std::sin;
    const Scalar theta = x[state_index::theta];
    const Scalar psi = theta + p_.shank.theta_eq_rad;
    const Scalar phi = flexion_rad(theta);
    const Scalar phi_dot = -x[state_index::omega];
    const auto& d = p_.passive;
    const auto& c = p_.muscle;
    const Scalar gravity = max_gravity_torque_Nm_ * sin(psi);
    const Scalar passive = d.d1 * (phi - d.phi0_rad) + d.d2 * phi_dot + d.d3 * exp(d.d4 * phi) -
                           d.d5 * exp(d.d6 * phi);
    const Scalar fatigue = Scalar(1) - x[state_index::fatigue_deficit];
    const Scalar fes = (c.c2 * phi * phi + c.c1 * phi + c.c0) * (Scalar(1) + c.c3 * phi_dot) *
                       x[state_index::activation] * fatigue;
    return {gravity, passive, fes};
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
    using std::cos;
    using std::exp;
    const Scalar one(1);
    const Scalar theta = x[state_index::theta];
    const Scalar alpha = x[state_index::activation];
    const Scalar deficit = x[state_index::fatigue_deficit];
    const Scalar fatigue = one - deficit;
    const Scalar psi = theta + p_.shank.theta_eq_rad;
    const Scalar phi = flexion_rad(theta);
    const Scalar phi_dot = -x[state_index::omega];
    const auto& d = p_.passive;
    const auto& c = p_.muscle;
    const Scalar inv_j = inv_inertia_per_kgm2_;

    // dφ/dθ = −1 and dφ̇/dω = −1.
    const Scalar dgravity_dtheta = max_gravity_torque_Nm_ * cos(psi);
    const Scalar dpassive_dphi = d.d1 + d.d3 * d.d4 * exp(d.d4 * phi) - d.d5 * d.d6 * exp(d.d6 * phi);
    const Scalar shape = c.c2 * phi * phi + c.c1 * phi + c.c0;
    const Scalar dshape_dphi = Scalar(2) * c.c2 * phi + c.c1;
    const Scalar velocity_gain = one + c.c3 * phi_dot;

    const Scalar dtau_dtheta = -dgravity_dtheta - dpassive_dphi - dshape_dphi * velocity_gain * alpha * fatigue;
    const Scalar dtau_domega = -d.d2 - shape * c.c3 * alpha * fatigue;
    const Scalar dtau_dalpha = shape * velocity_gain * fatigue;
    const Scalar dtau_ddeficit = -shape * velocity_gain * alpha;

    PlantJacobian<Scalar> jac = PlantJacobian<Scalar>::Zero();
    jac(0, 1) = one;
    jac(1, 0) = dtau_dtheta * inv_j;
    jac(1, 1) = dtau_domega * inv_j;
    jac(1, 2) = dtau_dalpha * inv_j;
    jac(1, 3) = dtau_ddeficit * inv_j;
    jac(2, 2) = -muscle_.inv_activation_tau_per_s;
    jac(3, 2) = (muscle_.one_minus_mu_min - deficit) * muscle_.inv_fatigue_tau_per_s +
                deficit * muscle_.inv_recovery_tau_per_s;
    jac(3, 3) = -alpha * muscle_.inv_fatigue_tau_per_s - (one - alpha) * muscle_.inv_recovery_tau_per_s;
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
