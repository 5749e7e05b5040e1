// The controller's own estimate of activation and fatigue (spec §4 step 6).
// Fatigue cannot be measured on a patient, so the scheduler reads this model
// instead (spec §9.6). It integrates the same expressions as the plant
// (muscle_dynamics.hpp) with the same RK4 substeps, so with nominal
// parameters μ̂ equals the plant's μ. Real-time safe.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/rk4.hpp"

namespace kneectl {

template <typename Scalar>
struct FatigueObserverState {
  Scalar activation = Scalar(0);
  Scalar fatigue_deficit = Scalar(0);  // 1 − μ̂
  [[nodiscard]] constexpr Scalar fatigue() const noexcept { return Scalar(1) - fatigue_deficit; }
};

template <typename Scalar>
class FatigueObserver {
 public:
  // Precondition: substeps >= 1, dt_s > 0, params validated.
  constexpr FatigueObserver(const MuscleDynamicsParams<Scalar>& params, Scalar dt_s, std::uint32_t substeps) noexcept
      : p_(params), rates_(MuscleRateConstants<Scalar>::from(params)), dt_s_(dt_s), substeps_(substeps) {}

  [[nodiscard]] constexpr const MuscleDynamicsParams<Scalar>& params() const noexcept { return p_; }

  // From t_k to t_{k+1} with the stimulation u held.
  void advance(FatigueObserverState<Scalar>& s, Scalar u) const noexcept {
    using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
    const auto rhs = [this, u](const Vec2& z) noexcept {
      const MuscleRates<Scalar> r = muscle_rates(rates_, z[0], z[1], u);
      return Vec2(r.activation_per_s, r.fatigue_deficit_per_s);
    };
    const Vec2 z = rk4_integrate(Vec2(s.activation, s.fatigue_deficit), dt_s_, substeps_, rhs);
    s.activation = z[0];
    s.fatigue_deficit = z[1];
  }

 private:
  MuscleDynamicsParams<Scalar> p_;
  MuscleRateConstants<Scalar> rates_;
  Scalar dt_s_;
  std::uint32_t substeps_;
};

}  // namespace kneectl
