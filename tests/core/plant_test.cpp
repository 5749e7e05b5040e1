// Plant (spec §3): derivative against a hand calculation written straight
// from the spec's equations (in μ, not the deficit the plant stores), sign
// conventions, and the muscle ODEs against their closed forms.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

#include "kneectl/plant.hpp"
#include "kneectl/rk4.hpp"

namespace {

using kneectl::KneePlant;
using kneectl::PlantInput;
using kneectl::PlantParams;
using kneectl::PlantState;
namespace si = kneectl::state_index;

struct HandState {
  double theta, omega, alpha, mu;
};

// Spec §3, term by term, as one would on paper.
std::array<double, 4> hand_derivative(const PlantParams<double>& p, HandState s, double tau_m, double u) {
  const double psi = s.theta + p.shank.theta_eq_rad;
  const double phi = std::numbers::pi / 2.0 - psi;
  const double phi_dot = -s.omega;
  const double G = p.shank.mass_kg * p.shank.gravity_mps2 * p.shank.com_distance_m * std::sin(psi);
  const auto& d = p.passive;
  const double tau_p = d.d1 * (phi - d.phi0_rad) + d.d2 * phi_dot + d.d3 * std::exp(d.d4 * phi) -
                       d.d5 * std::exp(d.d6 * phi);
  const auto& c = p.muscle;
  const double tau_ke = (c.c2 * phi * phi + c.c1 * phi + c.c0) * (1.0 + c.c3 * phi_dot) * s.alpha * s.mu;
  const auto& m = p.muscle.dynamics;
  const double omega_dot = (tau_m + tau_ke - G + tau_p) / p.shank.inertia_kgm2;
  const double alpha_dot = (u - s.alpha) / m.activation_tau_s;
  const double mu_dot =
      (m.mu_min - s.mu) * s.alpha / m.fatigue_tau_s + (1.0 - s.mu) * (1.0 - s.alpha) / m.recovery_tau_s;
  return {s.omega, omega_dot, alpha_dot, mu_dot};
}

PlantState<double> to_state(HandState s) {
  return kneectl::make_plant_state(s.theta, s.omega, s.alpha, s.mu);
}

TEST(Plant, DerivativeMatchesHandCalculationAtThreeStates) {
  PlantParams<double> p{};
  p.shank.theta_eq_rad = 0.05;  // exercise the offset too
  const KneePlant<double> plant(p);
  struct Case {
    HandState s;
    double tau_m, u;
  };
  const std::array<Case, 3> cases{{
      {{0.0, 0.0, 0.0, 1.0}, 0.0, 0.0},           // hanging, at rest, muscle fresh
      {{1.0472, -0.3, 0.073, 0.95}, 0.0, 0.2},    // near the 60° target, FES holding
      {{-0.2, 1.5, 0.6, 0.4}, 12.5, 1.0},         // flexed beyond hanging, moving, motor and FES on
  }};
  for (const Case& c : cases) {
    const auto expected = hand_derivative(p, c.s, c.tau_m, c.u);
    const PlantState<double> dx = plant.derivative(to_state(c.s), PlantInput<double>{c.tau_m, c.u});
    EXPECT_NEAR(dx[si::theta], expected[0], 1e-12);
    EXPECT_NEAR(dx[si::omega], expected[1], 1e-10 * std::max(1.0, std::abs(expected[1])));
    EXPECT_NEAR(dx[si::activation], expected[2], 1e-12);
    // The plant stores δ = 1 − μ, so dδ/dt = −dμ/dt.
    EXPECT_NEAR(-dx[si::fatigue_deficit], expected[3], 1e-14);
  }
}

TEST(Plant, HangingAtRestWithNoInputsFeelsOnlyThePassiveTorque) {
  PlantParams<double> p{};
  const KneePlant<double> plant(p);
  const auto tq = plant.torques(kneectl::make_plant_state(0.0, 0.0, 0.0, 1.0));
  EXPECT_DOUBLE_EQ(tq.gravity_Nm, 0.0);  // sin 0
  EXPECT_DOUBLE_EQ(tq.fes_Nm, 0.0);      // α = 0
  // φ = π/2 > φ0 = 1.2: the passive torque extends, toward φ0.
  EXPECT_GT(tq.passive_Nm, 0.0);
}

TEST(Plant, GravityLowersTheShank) {
  PlantParams<double> p{};
  p.passive = {};
  p.passive.d1 = p.passive.d2 = p.passive.d3 = p.passive.d5 = 0.0;
  const KneePlant<double> plant(p);
  const PlantInput<double> none{};
  EXPECT_LT(plant.derivative(kneectl::make_plant_state(0.5, 0.0, 0.0, 1.0), none)[si::omega], 0.0);
  EXPECT_GT(plant.derivative(kneectl::make_plant_state(-0.5, 0.0, 0.0, 1.0), none)[si::omega], 0.0);
  EXPECT_GT(plant.torques(kneectl::make_plant_state(0.5, 0.0, 0.0, 1.0)).gravity_Nm, 0.0);
}

TEST(Plant, PassiveTorqueRestoresTowardPhi0AndD2Damps) {
  PlantParams<double> p{};
  p.passive.d3 = 0.0;
  p.passive.d5 = 0.0;
  const KneePlant<double> plant(p);
  const double theta_at_phi0 = std::numbers::pi / 2.0 - p.passive.phi0_rad;
  // Extended past the rest angle (φ < φ0): the passive torque flexes (lowers θ).
  EXPECT_LT(plant.torques(kneectl::make_plant_state(theta_at_phi0 + 0.2, 0.0, 0.0, 1.0)).passive_Nm, 0.0);
  // Flexed past it (φ > φ0): it extends.
  EXPECT_GT(plant.torques(kneectl::make_plant_state(theta_at_phi0 - 0.2, 0.0, 0.0, 1.0)).passive_Nm, 0.0);
  EXPECT_NEAR(plant.torques(kneectl::make_plant_state(theta_at_phi0, 0.0, 0.0, 1.0)).passive_Nm, 0.0, 1e-12);
  // d2 opposes the velocity in θ, in both directions.
  const double at_rest = plant.torques(kneectl::make_plant_state(theta_at_phi0, 0.0, 0.0, 1.0)).passive_Nm;
  const double rising = plant.torques(kneectl::make_plant_state(theta_at_phi0, 0.5, 0.0, 1.0)).passive_Nm;
  const double falling = plant.torques(kneectl::make_plant_state(theta_at_phi0, -0.5, 0.0, 1.0)).passive_Nm;
  EXPECT_NEAR(rising - at_rest, -p.passive.d2 * 0.5, 1e-12);
  EXPECT_NEAR(falling - at_rest, p.passive.d2 * 0.5, 1e-12);
}

TEST(Plant, EndStopsPushBackAtTheExtremes) {
  PlantParams<double> p{};
  p.passive.d1 = p.passive.d2 = 0.0;
  const KneePlant<double> plant(p);
  // Hyperextension (φ < 0): the d5 term flexes hard.
  EXPECT_LT(plant.torques(kneectl::make_plant_state(std::numbers::pi / 2.0 + 0.3, 0.0, 0.0, 1.0)).passive_Nm,
            -10.0);
  // Deep flexion: the d3 term extends.
  EXPECT_GT(plant.torques(kneectl::make_plant_state(-1.2, 0.0, 0.0, 1.0)).passive_Nm, 0.1);
}

TEST(Plant, FesExtendsTheKnee) {
  const KneePlant<double> plant(PlantParams<double>{});
  const auto resting = kneectl::make_plant_state(1.0, 0.0, 0.0, 1.0);
  const auto stimulated = kneectl::make_plant_state(1.0, 0.0, 0.2, 1.0);
  EXPECT_GT(plant.torques(stimulated).fes_Nm, 0.0);
  EXPECT_GT(plant.derivative(stimulated, {})[si::omega], plant.derivative(resting, {})[si::omega]);
  // A fatigued muscle gives proportionally less.
  const auto tired = kneectl::make_plant_state(1.0, 0.0, 0.2, 0.5);
  EXPECT_NEAR(plant.torques(tired).fes_Nm, 0.5 * plant.torques(stimulated).fes_Nm, 1e-12);
}

TEST(Plant, MotorTorqueEntersOverInertia) {
  const PlantParams<double> p{};
  const KneePlant<double> plant(p);
  const auto x = kneectl::make_plant_state(0.3, 0.1, 0.1, 0.9);
  const double without = plant.derivative(x, {0.0, 0.0})[si::omega];
  const double with = plant.derivative(x, {10.0, 0.0})[si::omega];
  EXPECT_NEAR(with - without, 10.0 / p.shank.inertia_kgm2, 1e-12);
}

// With α held constant the fatigue ODE is linear: dμ/dt = a − b μ.
TEST(Plant, FatigueMatchesClosedFormForConstantActivation) {
  const PlantParams<double> p{};
  const KneePlant<double> plant(p);
  const auto& m = p.muscle.dynamics;
  for (const double alpha : {0.073, 0.3, 1.0}) {
    // u = α keeps α̇ = 0 exactly.
    const PlantInput<double> in{0.0, alpha};
    auto x = kneectl::make_plant_state(1.0, 0.0, alpha, 1.0);
    const double t_end_s = 30.0;
    const auto rhs = [&](const PlantState<double>& s) { return plant.derivative(s, in); };
    x = kneectl::rk4_integrate(x, t_end_s, 30000u, rhs);  // 1 ms steps
    const double a = m.mu_min * alpha / m.fatigue_tau_s + (1.0 - alpha) / m.recovery_tau_s;
    const double b = alpha / m.fatigue_tau_s + (1.0 - alpha) / m.recovery_tau_s;
    const double mu_exact = a / b + (1.0 - a / b) * std::exp(-b * t_end_s);
    EXPECT_NEAR(kneectl::fatigue_of(x), mu_exact, 1e-9) << "alpha " << alpha;
    EXPECT_DOUBLE_EQ(x[si::activation], alpha);
  }
}

TEST(Plant, ActivationStepResponseIsTheExponential) {
  const PlantParams<double> p{};
  const KneePlant<double> plant(p);
  const double u = 0.6;
  const PlantInput<double> in{0.0, u};
  auto x = kneectl::make_plant_state(0.5, 0.0, 0.0, 1.0);
  const auto rhs = [&](const PlantState<double>& s) { return plant.derivative(s, in); };
  const double tau = p.muscle.dynamics.activation_tau_s;
  for (int ms = 0; ms < 1000; ms += 10) {
    x = kneectl::rk4_integrate(x, 0.01, 10u, rhs);
    const double t_s = (ms + 10) / 1000.0;
    ASSERT_NEAR(x[si::activation], u * (1.0 - std::exp(-t_s / tau)), 1e-9) << "t " << t_s;
  }
}

TEST(StimulatorCurrent, FollowsEq4AndIsZeroWhenOff) {
  const kneectl::StimulatorParams<double> s{};
  EXPECT_EQ(s.current_mA(0.0), 0.0);
  EXPECT_NEAR(s.current_mA(1.0), 60.0, 1e-12);
  EXPECT_NEAR(s.current_mA(0.5), 18.1 + 0.5 * (60.0 - 18.1), 1e-12);
  EXPECT_NEAR(s.current_mA(1e-6), 18.1, 1e-4);  // just on: the threshold current
}

TEST(Parameters, ValidateNamesTheBadField) {
  PlantParams<double> p{};
  EXPECT_TRUE(p.shank.validate().ok());
  EXPECT_TRUE(p.passive.validate().ok());
  EXPECT_TRUE(p.muscle.validate().ok());
  p.shank.inertia_kgm2 = 0.0;
  EXPECT_STREQ(p.shank.validate().field, "inertia_kgm2");
  p.muscle.dynamics.mu_min = 1.0;
  EXPECT_STREQ(p.muscle.validate().field, "mu_min");
  p.passive.d4 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(p.passive.validate().field, "d4");
  kneectl::StimulatorParams<double> s{};
  s.saturation_current_mA = s.threshold_current_mA;
  EXPECT_STREQ(s.validate().field, "saturation_current_mA");
  s = {};
  s.threshold_current_mA = -1.0;
  EXPECT_STREQ(s.validate().field, "threshold_current_mA");
}

}  // namespace
