// The batched simulator's plant side (issue 23): the plant state, inputs and
// parameters of up to kMaxLanes scenarios in structure-of-arrays form, and
// the kernels that advance all lanes over one tick with error-controlled RK4
// substeps. Every lane's arithmetic is its own (element-wise SIMD, per-lane
// masks and per-lane substep counts), so a lane's result does not depend on
// its neighbours, its position or the kernel's width. The controllers stay
// scalar, one per lane (batch_runner.hpp). Not real-time code.
#pragma once

#include <cstddef>
#include <cstdint>

namespace kneectl::batch {

inline constexpr std::size_t kMaxLanes = 8;

// The error control (docs/performance.md, "rk4-adaptive"): each RK4 substep
// of size h carries the embedded third-order estimate of its local error,
// e = h/6 (k4 − k5), k5 = f(x_{n+1}) (the classic RK4 stages with the
// weights (1/6, 1/3, 1/3, 0, 1/6): third order, shown in the doc). A tick is
// accepted when every substep's e is within these absolute tolerances on
// every state; else the lane redoes the tick with more substeps, n (ε/½)^¼
// for the largest scaled error ε (the estimate grows as h^4), at least n+1.
// The next tick starts at that count for the accepted ε, at least n/2, so
// it grows before it fails. Substeps are whole numbers in [1, max_substeps]
// (kMaxAdaptiveSubsteps unless a test lowers it). A tick still over
// tolerance at the cap is accepted but marked `capped`, and the runner stops
// that scenario there as integrator_failed: it is never silent.
inline constexpr double kTolTheta_rad = 1e-10;
inline constexpr double kTolOmega_rad_s = 1e-9;
inline constexpr double kTolActivation = 1e-10;
inline constexpr double kTolFatigueDeficit = 1e-10;
inline constexpr double kMinAdaptiveSubsteps = 1.0;
inline constexpr double kMaxAdaptiveSubsteps = 64.0;

// The per-lane parameters in one list, kept in step with PlantParams (a
// static_assert in batch_runner.cpp counts its fields): X(lane array, where
// Kernel::Context keeps it, its value from PlantParams<double> p and
// MuscleRateConstants<double> m).
#define KNEECTL_BATCH_PARAM_FIELDS(X)                                       \
  X(theta_eq_rad, p.shank.theta_eq_rad, p.shank.theta_eq_rad)               \
  X(max_gravity_Nm, max_gravity_Nm, max_gravity_torque_Nm(p.shank))         \
  X(inv_inertia_per_kgm2, inv_inertia, 1.0 / p.shank.inertia_kgm2)          \
  X(phi0_rad, p.passive.phi0_rad, p.passive.phi0_rad)                       \
  X(d1, p.passive.d1, p.passive.d1)                                         \
  X(d2, p.passive.d2, p.passive.d2)                                         \
  X(d3, p.passive.d3, p.passive.d3)                                         \
  X(d4, p.passive.d4, p.passive.d4)                                         \
  X(d5, p.passive.d5, p.passive.d5)                                         \
  X(d6, p.passive.d6, p.passive.d6)                                         \
  X(c0, p.muscle.c0, p.muscle.c0)                                           \
  X(c1, p.muscle.c1, p.muscle.c1)                                           \
  X(c2, p.muscle.c2, p.muscle.c2)                                           \
  X(c3, p.muscle.c3, p.muscle.c3)                                           \
  X(inv_activation_tau_per_s, muscle.inv_activation_tau_per_s, m.inv_activation_tau_per_s) \
  X(inv_fatigue_tau_per_s, muscle.inv_fatigue_tau_per_s, m.inv_fatigue_tau_per_s)          \
  X(inv_recovery_tau_per_s, muscle.inv_recovery_tau_per_s, m.inv_recovery_tau_per_s)       \
  X(one_minus_mu_min, muscle.one_minus_mu_min, m.one_minus_mu_min)

// Lane i of every array belongs to one scenario. The runner fills the
// parameters and the state when a scenario enters a lane, the inputs every
// tick; the kernels keep the torques at the current state and the substeps.
struct PlantLanes {
  // state x = [θ, ω, α, δ]
  alignas(64) double theta_rad[kMaxLanes]{};
  alignas(64) double omega_rad_s[kMaxLanes]{};
  alignas(64) double activation[kMaxLanes]{};
  alignas(64) double fatigue_deficit[kMaxLanes]{};
  // inputs held over the tick
  alignas(64) double motor_torque_Nm[kMaxLanes]{};
  alignas(64) double u_fes[kMaxLanes]{};
  // eqs 1–3 at the current state (set by prime() and advance())
  alignas(64) double gravity_Nm[kMaxLanes]{};
  alignas(64) double passive_Nm[kMaxLanes]{};
  alignas(64) double fes_Nm[kMaxLanes]{};
  // the adaptive state and the work done
  alignas(64) double substeps[kMaxLanes]{};       // of the next tick (a whole number)
  alignas(64) double torque_evaluations[kMaxLanes]{};  // eqs 1–3 evaluations (sin + 2 exp each) since the lane was filled
  alignas(64) double dt_s[kMaxLanes]{};
  // 1: advance() integrates this lane; 0: it leaves the lane as it is
  alignas(64) double active[kMaxLanes]{};
  // the substep cap (kMaxAdaptiveSubsteps unless a test lowers it), and
  // 1 once a tick of the lane was accepted over tolerance at that cap
  alignas(64) double max_substeps[kMaxLanes]{};
  alignas(64) double capped[kMaxLanes]{};
  // parameters (PlantParams and what KneePlant derives from them)
#define KNEECTL_BATCH_LANE_ARRAY(lane, member, source) alignas(64) double lane[kMaxLanes]{};
  KNEECTL_BATCH_PARAM_FIELDS(KNEECTL_BATCH_LANE_ARRAY)
#undef KNEECTL_BATCH_LANE_ARRAY
};

// One instruction set's kernels over the first `width` lanes.
struct PlantKernel {
  const char* name;   // "sse2", "avx2"
  std::size_t width;  // lanes per call
  void (*prime)(PlantLanes&) noexcept;    // torques at the current state, every lane
  void (*advance)(PlantLanes&) noexcept;  // one tick of the active lanes
};

// The kernels built into this program: the x86-64 baseline (SSE2, 2 lanes),
// always; AVX2 (4 lanes) when this build compiled it in.
[[nodiscard]] const PlantKernel& sse2_kernel() noexcept;
[[nodiscard]] const PlantKernel* avx2_kernel() noexcept;  // nullptr when not built in
// The kernel used by default: AVX2 when built and the CPU has it, else SSE2.
// KNEECTL_SIMD=sse2 in the environment forces the baseline.
[[nodiscard]] const PlantKernel& default_kernel() noexcept;

}  // namespace kneectl::batch
