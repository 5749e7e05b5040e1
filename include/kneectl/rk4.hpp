// Classic fixed-step fourth-order Runge–Kutta over any right-hand side.
// Real-time safe when the state type and the right-hand side are (fixed-size
// Eigen vectors, plain structs with + and scalar *).
#pragma once

#include <cstdint>

namespace kneectl {

// One RK4 step of size h for dx/dt = rhs(x) (autonomous: inputs are held).
template <typename State, typename Scalar, typename Rhs>
[[nodiscard]] constexpr State rk4_step(const State& x, Scalar h, const Rhs& rhs) noexcept {
  const Scalar half_h = h / Scalar(2);
  const State k1 = rhs(x);
  const State k2 = rhs(State(x + half_h * k1));
  const State k3 = rhs(State(x + half_h * k2));
  const State k4 = rhs(State(x + h * k3));
  return State(x + (h / Scalar(6)) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4));
}

// `substeps` equal RK4 steps covering `span`. Precondition: substeps >= 1.
template <typename State, typename Scalar, typename Rhs>
[[nodiscard]] constexpr State rk4_integrate(State x, Scalar span, std::uint32_t substeps, const Rhs& rhs) noexcept {
  const Scalar h = span / static_cast<Scalar>(substeps);
  for (std::uint32_t i = 0; i < substeps; ++i) x = rk4_step(x, h, rhs);
  return x;
}

}  // namespace kneectl
