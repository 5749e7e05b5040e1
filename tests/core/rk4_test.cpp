// RK4 is fourth order: halving the step divides the global error by 2^4.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "kneectl/rk4.hpp"

namespace {

TEST(Rk4, FourthOrderConvergenceOnALinearOde) {
  // x' = A x, a damped oscillator, exact solution via the matrix exponential
  // of a 2x2 with complex eigenvalues written out by hand.
  using Vec2 = Eigen::Vector2d;
  const double zeta_w = 0.5, wd = 3.0;  // eigenvalues −0.5 ± 3i
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -(zeta_w * zeta_w + wd * wd), -2.0 * zeta_w;
  const auto rhs = [&](const Vec2& x) { return Vec2(a * x); };
  const double t_end = 2.0;
  // x(0) = (1, 0): x(t) = e^{−ζw t}(cos wd t + ζw/wd sin wd t), x'(t) = −(ζw² + wd²)/wd e^{−ζw t} sin wd t
  const double decay = std::exp(-zeta_w * t_end);
  const Vec2 exact(decay * (std::cos(wd * t_end) + zeta_w / wd * std::sin(wd * t_end)),
                   -(zeta_w * zeta_w + wd * wd) / wd * decay * std::sin(wd * t_end));
  double previous_error = 0.0;
  // Steps small enough (|λ| h ≤ 0.04) that the leading error term dominates.
  for (const std::uint32_t steps : {160u, 320u, 640u, 1280u}) {
    const Vec2 x = kneectl::rk4_integrate(Vec2(1.0, 0.0), t_end, steps, rhs);
    const double error = (x - exact).norm();
    if (previous_error > 0.0) {
      EXPECT_NEAR(previous_error / error, 16.0, 1.0) << "steps " << steps;
    }
    previous_error = error;
  }
}

TEST(Rk4, ExactForCubicPolynomialsInTime) {
  // dx/dt for the autonomous system (t, x) with x' = t^3: RK4 integrates
  // polynomials up to degree 3 in t exactly.
  using Vec2 = Eigen::Vector2d;
  const auto rhs = [](const Vec2& s) { return Vec2(1.0, s[0] * s[0] * s[0]); };
  const Vec2 x = kneectl::rk4_integrate(Vec2(0.0, 0.0), 2.0, 4u, rhs);
  EXPECT_NEAR(x[1], 2.0 * 2.0 * 2.0 * 2.0 / 4.0, 1e-12);
}

}  // namespace
