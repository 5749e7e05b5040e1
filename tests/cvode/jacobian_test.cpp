// KneePlant::jacobian (the analytic ∂f/∂x CVODE's Newton iteration uses)
// against central finite differences of KneePlant::derivative.
//
// Tolerance choice (scale-aware, per entry): |J_ij − FD_ij| ≤ 1e-6 · max(1, |J_ij|).
// Entries of row ω̇ reach a few hundred 1/s², the fatigue row is ~1e-2, so a
// pure relative test would be meaningless for the many exact zeros and a pure
// absolute one too loose for the small rows; max(1, |J_ij|) is relative for
// large entries and absolute (1e-6) for small ones. The central-difference
// step h_j = cbrt(ε)·max(1, |x_j|) ≈ 6e-6 balances truncation (h²·f''') and
// round-off (ε·|f|/h); the resulting FD error is ~1e-9 here, far inside 1e-6.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "kneectl/plant.hpp"

namespace {

using kneectl::KneePlant;
using kneectl::PlantInput;
using kneectl::PlantJacobian;
using kneectl::PlantParams;
using kneectl::PlantState;

PlantJacobian<double> central_differences(const KneePlant<double>& plant, const PlantState<double>& x,
                                          const PlantInput<double>& u) {
  const double step_scale = std::cbrt(std::numeric_limits<double>::epsilon());
  PlantJacobian<double> fd;
  for (Eigen::Index j = 0; j < 4; ++j) {
    const double h = step_scale * std::max(1.0, std::abs(x[j]));
    PlantState<double> plus = x;
    PlantState<double> minus = x;
    plus[j] += h;
    minus[j] -= h;
    // The actual spacing after rounding x ± h, not 2h.
    const double spacing = plus[j] - minus[j];
    fd.col(j) = (plant.derivative(plus, u) - plant.derivative(minus, u)) / spacing;
  }
  return fd;
}

struct Case {
  const char* name;
  double theta_rad, omega_rad_s, activation, fatigue;
  double tau_m_Nm, u_fes;
};

// φ = π/2 − θ (θ_eq = 0): the extension end stop (d5 e^{d6 φ}) dominates as φ → 0
// and beyond (hyperextension, θ > π/2); the flexion stop (d3 e^{d4 φ}) for large φ.
constexpr double half_pi = std::numbers::pi / 2.0;
const std::array<Case, 7> cases{{
    {"hanging_at_rest_fresh", 0.0, 0.0, 0.0, 1.0, 0.0, 0.0},
    {"holding_60deg_under_fes", 1.0472, -0.3, 0.073, 0.95, 0.0, 0.2},
    {"moving_fast_fatigued", 0.4, 2.5, 0.6, 0.4, 12.5, 1.0},
    {"near_extension_stop", half_pi - 0.05, 0.8, 0.35, 0.9, -3.0, 0.5},
    {"hyperextended_past_stop", half_pi + 0.2, -1.2, 0.9, 0.7, 0.0, 0.8},
    {"deep_flexion_stop", -1.1, -0.7, 0.2, 0.93, 30.0, 0.1},
    {"fully_fatigued_full_activation", 0.8, 0.1, 1.0, 2.61e-9, 0.0, 1.0},
}};

void expect_jacobian_matches(const PlantParams<double>& params, const Case& c) {
  const KneePlant<double> plant(params);
  const PlantState<double> x = kneectl::make_plant_state(c.theta_rad, c.omega_rad_s, c.activation, c.fatigue);
  const PlantInput<double> u{c.tau_m_Nm, c.u_fes};
  const PlantJacobian<double> analytic = plant.jacobian(x, u);
  const PlantJacobian<double> fd = central_differences(plant, x, u);
  for (Eigen::Index i = 0; i < 4; ++i) {
    for (Eigen::Index j = 0; j < 4; ++j) {
      const double bound = 1e-6 * std::max(1.0, std::abs(analytic(i, j)));
      EXPECT_LE(std::abs(analytic(i, j) - fd(i, j)), bound)
          << c.name << ": J(" << i << "," << j << ") analytic " << analytic(i, j) << " vs FD " << fd(i, j);
    }
  }
}

TEST(PlantJacobian, MatchesCentralDifferencesWithPaperParameters) {
  for (const Case& c : cases) expect_jacobian_matches(PlantParams<double>{}, c);
}

TEST(PlantJacobian, MatchesCentralDifferencesWithOffsetAndStifferStops) {
  // θ_eq ≠ 0 and steeper end stops exercise the ψ/φ offsets and the exponentials.
  PlantParams<double> p{};
  p.shank.theta_eq_rad = 0.15;
  p.passive.d3 = 0.01;
  p.passive.d4 = 5.0;
  p.passive.d5 = 3.0;
  p.passive.d6 = -14.0;
  p.muscle.c3 = 0.3;
  for (const Case& c : cases) expect_jacobian_matches(p, c);
}

TEST(PlantJacobian, IndependentOfTheHeldInputs) {
  // The inputs enter affinely, so ∂f/∂x must not change with τ_m or u.
  const KneePlant<double> plant(PlantParams<double>{});
  const PlantState<double> x = kneectl::make_plant_state(0.7, -0.4, 0.3, 0.96);
  const PlantJacobian<double> j0 = plant.jacobian(x, {0.0, 0.0});
  const PlantJacobian<double> j1 = plant.jacobian(x, {40.0, 1.0});
  EXPECT_EQ(j0, j1);
  // ...and finite differences agree that the input-dependent rows do not move.
  const PlantJacobian<double> fd1 = central_differences(plant, x, {40.0, 1.0});
  EXPECT_LE((fd1 - j1).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, j1.cwiseAbs().maxCoeff()));
}

}  // namespace
