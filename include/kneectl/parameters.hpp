// Physical parameters of the knee plant (spec §3). Plain aggregates, validated
// once at configuration time; validate() never throws and never allocates.
#pragma once

#include <cmath>

namespace kneectl {

// What validate() found wrong: the offending field (its member name, relative
// to its section), what was expected, and the section it sits in, filled in
// as ControllerConfig::validate() descends (`in("motor_pid")`): section
// "motor_pid", field "kp" is the member path motor_pid.kp. A cross-check of
// ControllerConfig names its field by the full path with no section
// ("reference.target_rad"). The C API and the loader turn the member path
// into their own names (kneectl_fields.hpp, the schema) without guessing.
// All three point at literals: no allocation, usable in constexpr.
struct ParamError {
  const char* field = nullptr;
  const char* expected = nullptr;
  const char* section = nullptr;  // nullptr: field is relative to ControllerConfig
  [[nodiscard]] constexpr bool ok() const noexcept { return field == nullptr; }
  // This error inside `name` (a member path such as "model.shank"); an error
  // that already carries its section keeps it.
  [[nodiscard]] constexpr ParamError in(const char* name) const noexcept {
    return {field, expected, section != nullptr || field == nullptr ? section : name};
  }
};

// The largest current any configuration may ask for: research stimulators stop
// there (RehaMove3 / ScienceMode4 reject |I| > 130 mA). The one place the
// number is written: the validators and the loader's schema ranges use it.
inline constexpr double kStimulatorHardLimit_mA = 130.0;

namespace detail {
template <typename Scalar>
[[nodiscard]] constexpr bool finite(Scalar v) noexcept {
  return std::isfinite(v);
}
template <typename Scalar>
[[nodiscard]] constexpr bool positive_finite(Scalar v) noexcept {
  return std::isfinite(v) && v > Scalar(0);
}
}  // namespace detail

// Shank and foot as one rigid body about the knee axis.
template <typename Scalar>
struct ShankParams {
  Scalar mass_kg = Scalar(4.23);
  Scalar com_distance_m = Scalar(0.37);
  Scalar inertia_kgm2 = Scalar(0.769);  // about the knee axis, not the centre of mass
  Scalar gravity_mps2 = Scalar(10);
  Scalar theta_eq_rad = Scalar(0);  // offset of θ from the hanging position (spec §9.3)

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::positive_finite(mass_kg)) return {"mass_kg", "a finite number > 0"};
    if (!detail::finite(com_distance_m)) return {"com_distance_m", "a finite number"};
    if (!detail::positive_finite(inertia_kgm2)) return {"inertia_kgm2", "a finite number > 0"};
    if (!detail::finite(gravity_mps2)) return {"gravity_mps2", "a finite number"};
    if (!detail::finite(theta_eq_rad)) return {"theta_eq_rad", "a finite number"};
    return {};
  }
};

// Passive joint torque of eq 2 (ligaments, tendons, orthosis), written in the
// anatomical flexion angle φ.
template <typename Scalar>
struct PassiveParams {
  Scalar phi0_rad = Scalar(1.2);  // passive rest flexion
  Scalar d1 = Scalar(2.0);        // N·m/rad, stiffness
  Scalar d2 = Scalar(4.0);        // N·m·s/rad, damping
  Scalar d3 = Scalar(0.001);      // N·m, flexion end stop gain
  Scalar d4 = Scalar(4.0);        // 1/rad
  Scalar d5 = Scalar(2.0);        // N·m, extension end stop gain
  Scalar d6 = Scalar(-10.0);      // 1/rad

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    // Every coefficient of eq 2 only needs to be finite (signs are the model's choice).
    const struct {
      const char* name;
      Scalar value;
    } coefficients[] = {{"phi0_rad", phi0_rad}, {"d1", d1}, {"d2", d2}, {"d3", d3}, {"d4", d4}, {"d5", d5}, {"d6", d6}};
    for (const auto& c : coefficients)
      if (!detail::finite(c.value)) return {c.name, "a finite number"};
    return {};
  }
};

// Activation and fatigue time constants (eqs 5–6). The plant and the
// controller's fatigue observer each hold one copy.
template <typename Scalar>
struct MuscleDynamicsParams {
  Scalar activation_tau_s = Scalar(0.26);
  Scalar fatigue_tau_s = Scalar(29.17);
  Scalar recovery_tau_s = Scalar(48.09);
  Scalar mu_min = Scalar(2.61e-9);

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::positive_finite(activation_tau_s)) return {"activation_tau_s", "a finite number > 0"};
    if (!detail::positive_finite(fatigue_tau_s)) return {"fatigue_tau_s", "a finite number > 0"};
    if (!detail::positive_finite(recovery_tau_s)) return {"recovery_tau_s", "a finite number > 0"};
    if (!(detail::finite(mu_min) && mu_min > Scalar(0) && mu_min < Scalar(1)))
      return {"mu_min", "a finite number in (0, 1)"};
    return {};
  }
};

// Quadriceps torque of eq 3 plus its activation/fatigue dynamics.
template <typename Scalar>
struct MuscleParams {
  Scalar c0 = Scalar(95.95);    // N·m
  Scalar c1 = Scalar(278.11);   // N·m/rad
  Scalar c2 = Scalar(-139.05);  // N·m/rad²
  Scalar c3 = Scalar(0.1);      // s/rad, force–velocity
  MuscleDynamicsParams<Scalar> dynamics{};

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!detail::finite(c0)) return {"c0", "a finite number"};
    if (!detail::finite(c1)) return {"c1", "a finite number"};
    if (!detail::finite(c2)) return {"c2", "a finite number"};
    if (!detail::finite(c3)) return {"c3", "a finite number"};
    return dynamics.validate();
  }
};

// Current mapping of eq 4: the controller's (u to current) and the simulated
// patient's (delivered current to recruitment, ClosedLoopConfig::patient_stimulator).
template <typename Scalar>
struct StimulatorParams {
  Scalar threshold_current_mA = Scalar(18.1);
  Scalar saturation_current_mA = Scalar(60);

  [[nodiscard]] constexpr ParamError validate() const noexcept {
    if (!(detail::finite(threshold_current_mA) && threshold_current_mA >= Scalar(0)))
      return {"threshold_current_mA", "a finite number >= 0"};
    if (!(detail::finite(saturation_current_mA) && saturation_current_mA > threshold_current_mA))
      return {"saturation_current_mA", "a finite number > threshold_current_mA"};
    if (!(saturation_current_mA <= Scalar(kStimulatorHardLimit_mA))) return {"saturation_current_mA", "a current <= 130 mA"};
    return {};
  }

  // Eq 4, with the stimulator switched off (0 mA) when u = 0.
  [[nodiscard]] constexpr Scalar current_mA(Scalar u) const noexcept {
    if (u <= Scalar(0)) return Scalar(0);
    return threshold_current_mA + u * (saturation_current_mA - threshold_current_mA);
  }
};

template <typename Scalar>
struct PlantParams {
  ShankParams<Scalar> shank{};
  PassiveParams<Scalar> passive{};
  MuscleParams<Scalar> muscle{};
};

}  // namespace kneectl
