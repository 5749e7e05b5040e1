// Where the controller's fatigue estimate μ̂ comes from, chosen once, at
// configuration (issue 19): the open-loop observer (spec §4 step 6, the
// paper; fatigue_observer.hpp) or the estimator corrected by θ (issue 15;
// fatigue_estimator.hpp). The tick reads μ̂ through FatigueTracker only, so
// it never asks which one runs. Real-time safe: noexcept, no heap.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include "kneectl/fatigue_estimator.hpp"
#include "kneectl/fatigue_observer.hpp"
#include "kneectl/parameters.hpp"

namespace kneectl {

// Where the scheduler's fatigue comes from.
enum class FatigueSource : std::uint8_t {
  observer,  // the controller's model (what firmware can do)
  // The simulated μ (the paper's choice; simulation only): not the
  // controller's own, so the caller hands it to tick() each tick, and the
  // controller's observer still runs and is reported.
  plant,
  estimator,  // the controller's fatigue estimator, corrected by θ (issue 15)
};

// What the tick takes from the fatigue model: μ̂ and its σ (NaN with the
// observer, which carries no uncertainty), and the μ the scheduler reads.
template <typename Scalar>
struct FatigueReading {
  Scalar fatigue;
  Scalar fatigue_std;
  Scalar for_scheduler;
  Scalar disturbance_Nm;  // the estimator's d̂ (issue 24); NaN without the disturbance state
};

// The controller's fatigue model behind one interface. Its run state lives
// in the caller's state struct (ControllerState: members `observer` and
// `estimator`), so the controller state stays one small copyable struct.
template <typename Scalar>
class FatigueTracker {
 public:
  // source: observer or estimator (plant is the observer here: its μ comes
  // with each tick). Precondition: the parameters validated.
  FatigueTracker(FatigueSource source, const MuscleDynamicsParams<Scalar>& observer, const PlantParams<Scalar>& model,
                 const FatigueEstimatorConfig<Scalar>& estimator, Scalar dt_s, std::uint32_t substeps) noexcept
      : observer_(observer, dt_s, substeps),
        estimator_(model, estimator, dt_s, substeps),
        estimated_(kHasFatigueEstimator && source == FatigueSource::estimator) {}

  // Without the estimator compiled in (KNEECTL_FATIGUE_ESTIMATOR=0) this is
  // false at compile time, so its branches leave the firmware.
  [[nodiscard]] bool estimated() const noexcept { return static_cast<bool>(estimated_); }

  template <typename State>
  void reset(State& s) const noexcept {
    estimator_.reset(s.estimator);
  }

  // Missed ticks: the muscle (and, for the estimator, the whole knee) had the
  // held commands. The estimator predicts over the span at once; the
  // observer steps tick by tick (the caller bounds `ticks`).
  template <typename State>
  void catch_up(State& s, std::uint32_t ticks, Scalar torque_Nm, Scalar u_fes) const noexcept {
    if (estimated()) {
      if (ticks > 0) estimator_.predict(s.estimator, torque_Nm, u_fes, ticks);
    } else {
      for (std::uint32_t i = 0; i < ticks; ++i) advance_observer(s.observer, u_fes);
    }
  }

  // μ̂ at t_k. The estimator takes θ_k in first, unless a fault is latched (a
  // sample the supervisor faults must not reach the filter; while faulted
  // it only predicts); any non-finite number in its estimate or covariance
  // shows as a NaN μ̂, which the supervisor latches. `plant_fatigue`, when
  // given, is what the scheduler reads instead (FatigueSource::plant).
  template <typename State>
  [[nodiscard]] FatigueReading<Scalar> read(State& s, Scalar theta_rad, bool faulted,
                                            const Scalar* plant_fatigue) const noexcept {
    constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    FatigueReading<Scalar> r{s.observer.fatigue(), nan, nan, nan};
    if (estimated()) {
      if (!faulted) estimator_.correct(s.estimator, theta_rad);
      const bool finite = s.estimator.finite();
      r.fatigue = finite ? s.estimator.fatigue() : nan;
      r.fatigue_std = finite ? s.estimator.fatigue_std() : nan;
      if (estimator_.with_disturbance()) r.disturbance_Nm = finite ? s.estimator.disturbance() : nan;
    }
    r.for_scheduler = plant_fatigue != nullptr ? *plant_fatigue : r.fatigue;
    return r;
  }

  // The end of a tick: the model follows the commands actually given.
  template <typename State>
  void follow(State& s, Scalar torque_Nm, Scalar u_fes) const noexcept {
    if (estimated()) estimator_.predict(s.estimator, torque_Nm, u_fes);
    else advance_observer(s.observer, u_fes);
  }

  // μ̂, its σ, the activation α̂ and the strength scale s with its σ (s = 1
  // and σ NaN with the observer, which has no uncertainty estimate).
  template <typename State>
  [[nodiscard]] Scalar fatigue(const State& s) const noexcept {
    return estimated() ? s.estimator.fatigue() : s.observer.fatigue();
  }
  template <typename State>
  [[nodiscard]] Scalar fatigue_std(const State& s) const noexcept {
    return estimated() ? s.estimator.fatigue_std() : std::numeric_limits<Scalar>::quiet_NaN();
  }
  template <typename State>
  [[nodiscard]] Scalar activation(const State& s) const noexcept {
    return estimated() ? s.estimator.activation() : s.observer.activation;
  }
  template <typename State>
  [[nodiscard]] Scalar strength(const State& s) const noexcept {
    return estimated() ? s.estimator.strength() : Scalar(1);
  }
  template <typename State>
  [[nodiscard]] Scalar strength_std(const State& s) const noexcept {
    return estimated() ? s.estimator.strength_std() : std::numeric_limits<Scalar>::quiet_NaN();
  }

  // μ̂ and α̂ set from outside (a resumed session): both models take them.
  template <typename State>
  void seed(State& s, Scalar fatigue, Scalar activation) const noexcept {
    s.observer.fatigue_deficit = Scalar(1) - fatigue;
    s.observer.activation = activation;
    estimator_.seed(s.estimator, fatigue, activation);
  }

 private:
  // One call site for the observer's RK4 (it is the tick's largest part), so
  // the missed-tick catch-up does not inline a second copy into firmware flash.
  [[gnu::noinline]] void advance_observer(FatigueObserverState<Scalar>& s, Scalar u_fes) const noexcept {
    observer_.advance(s, u_fes);
  }

  // Without the estimator there is no choice to remember.
  struct NoChoice {
    constexpr explicit NoChoice(bool) noexcept {}
    constexpr explicit operator bool() const noexcept { return false; }
  };

  FatigueObserver<Scalar> observer_;
  [[no_unique_address]] EstimatorOf<Scalar> estimator_;
  [[no_unique_address]] std::conditional_t<kHasFatigueEstimator, bool, NoChoice> estimated_;
};

}  // namespace kneectl
