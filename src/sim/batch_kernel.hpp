// The plant kernels of batch_lanes.hpp for one xsimd architecture. Included
// only by the per-architecture files (batch_kernel_sse2.cpp,
// batch_kernel_avx2.cpp), each compiled for its instruction set; everything
// here is in an unnamed namespace so that no inline function compiled with
// AVX2 can be picked by the linker for code that runs on an SSE2-only CPU.
// The plant's own free functions (plant.hpp, muscle_dynamics.hpp) are
// instantiated on xsimd batches, so the model is written once.
#pragma once

#include <xsimd/xsimd.hpp>

#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/plant.hpp"
#include "sim/batch_lanes.hpp"

namespace kneectl::batch {
namespace {

template <class Arch>
struct Kernel {
  using B = xsimd::batch<double, Arch>;
  using M = xsimd::batch_bool<double, Arch>;
  static constexpr std::size_t W = B::size;

  struct State {
    B theta, omega, activation, deficit;
  };

  struct Context {
    PlantParams<B> p;
    MuscleRateConstants<B> muscle;
    B max_gravity_Nm, inv_inertia, motor_Nm, u;
  };

  static B at(const double* a) noexcept { return B::load_aligned(a); }

  static constexpr double kTargetError = 0.5;

  static Context context(const PlantLanes& s) noexcept {
    Context c{};
#define KNEECTL_BATCH_LOAD(lane, member, source) c.member = at(s.lane);
    KNEECTL_BATCH_PARAM_FIELDS(KNEECTL_BATCH_LOAD)
#undef KNEECTL_BATCH_LOAD
    c.motor_Nm = at(s.motor_torque_Nm);
    c.u = at(s.u_fes);
    return c;
  }

  // Eqs 1–3 (the sin and the two exp): what every stage pays for.
  static TorqueBreakdown<B> torques(const Context& c, const State& x) noexcept {
    const KneeTerms<B> t = knee_terms(c.p, x.theta, x.omega);
    return knee_torques(c.p, c.max_gravity_Nm, t, x.activation, B(1.0) - x.deficit);
  }

  // dx/dt from the torques at x, in KneePlant::derivative's order.
  static State rates(const Context& c, const State& x, const TorqueBreakdown<B>& tq) noexcept {
    const MuscleRates<B> m = muscle_rates(c.muscle, x.activation, x.deficit, c.u);
    return {x.omega, (c.motor_Nm + tq.fes_Nm - tq.gravity_Nm + tq.passive_Nm) * c.inv_inertia, m.activation_per_s,
            m.fatigue_deficit_per_s};
  }

  static State axpy(const State& x, const B& a, const State& k) noexcept {
    return {x.theta + a * k.theta, x.omega + a * k.omega, x.activation + a * k.activation, x.deficit + a * k.deficit};
  }
  static B combine(const B& x, const B& sixth_h, const B& k1, const B& k2, const B& k3, const B& k4) noexcept {
    return x + sixth_h * (k1 + B(2.0) * k2 + B(2.0) * k3 + k4);
  }
  static State select(const M& m, const State& a, const State& b) noexcept {
    return {xsimd::select(m, a.theta, b.theta), xsimd::select(m, a.omega, b.omega),
            xsimd::select(m, a.activation, b.activation), xsimd::select(m, a.deficit, b.deficit)};
  }
  static TorqueBreakdown<B> select(const M& m, const TorqueBreakdown<B>& a, const TorqueBreakdown<B>& b) noexcept {
    return {xsimd::select(m, a.gravity_Nm, b.gravity_Nm), xsimd::select(m, a.passive_Nm, b.passive_Nm),
            xsimd::select(m, a.fes_Nm, b.fes_Nm)};
  }

  static void store(PlantLanes& s, std::size_t i, const State& x, const TorqueBreakdown<B>& tq) noexcept {
    x.theta.store_aligned(s.theta_rad + i);
    x.omega.store_aligned(s.omega_rad_s + i);
    x.activation.store_aligned(s.activation + i);
    x.deficit.store_aligned(s.fatigue_deficit + i);
    tq.gravity_Nm.store_aligned(s.gravity_Nm + i);
    tq.passive_Nm.store_aligned(s.passive_Nm + i);
    tq.fes_Nm.store_aligned(s.fes_Nm + i);
  }

  static void prime(PlantLanes& s) noexcept {
    const Context c = context(s);
    const State x{at(s.theta_rad), at(s.omega_rad_s), at(s.activation), at(s.fatigue_deficit)};
    store(s, 0, x, torques(c, x));
  }

  static void advance(PlantLanes& s) noexcept {
    const Context c = context(s);
    const State x0{at(s.theta_rad), at(s.omega_rad_s), at(s.activation), at(s.fatigue_deficit)};
    const TorqueBreakdown<B> tq0{at(s.gravity_Nm), at(s.passive_Nm), at(s.fes_Nm)};
    const B dt = at(s.dt_s);
    const B one(1.0);
    const B zero(0.0);
    const B cap = at(s.max_substeps);
    B n = at(s.substeps);
    B evaluations = at(s.torque_evaluations);
    M pending = at(s.active) != zero;
    M capped = at(s.capped) != zero;
    State accepted_x = x0;
    TorqueBreakdown<B> accepted_tq = tq0;
    B accepted_error = zero;
    while (xsimd::any(pending)) {
      const B h = dt / n;
      const B half_h = h / B(2.0);
      const B sixth_h = h / B(6.0);
      State x = x0;
      TorqueBreakdown<B> tq = tq0;
      B max_error = zero;
      alignas(64) double lane_steps[W];
      xsimd::select(pending, n, zero).store_aligned(lane_steps);
      double steps = 0.0;
      for (const double v : lane_steps) steps = v > steps ? v : steps;
      for (double i = 0.0; i < steps; i += 1.0) {
        const M m = pending && (B(i) < n);
        const State k1 = rates(c, x, tq);
        const State x2 = axpy(x, half_h, k1);
        const State k2 = rates(c, x2, torques(c, x2));
        const State x3 = axpy(x, half_h, k2);
        const State k3 = rates(c, x3, torques(c, x3));
        const State x4 = axpy(x, h, k3);
        const State k4 = rates(c, x4, torques(c, x4));
        const State xn{combine(x.theta, sixth_h, k1.theta, k2.theta, k3.theta, k4.theta),
                       combine(x.omega, sixth_h, k1.omega, k2.omega, k3.omega, k4.omega),
                       combine(x.activation, sixth_h, k1.activation, k2.activation, k3.activation, k4.activation),
                       combine(x.deficit, sixth_h, k1.deficit, k2.deficit, k3.deficit, k4.deficit)};
        const TorqueBreakdown<B> tqn = torques(c, xn);
        const State k5 = rates(c, xn, tqn);  // = the next substep's k1 (FSAL)
        const B error = xsimd::max(
            xsimd::max(xsimd::abs(sixth_h * (k4.theta - k5.theta)) * B(1.0 / kTolTheta_rad),
                       xsimd::abs(sixth_h * (k4.omega - k5.omega)) * B(1.0 / kTolOmega_rad_s)),
            xsimd::max(xsimd::abs(sixth_h * (k4.activation - k5.activation)) * B(1.0 / kTolActivation),
                       xsimd::abs(sixth_h * (k4.deficit - k5.deficit)) * B(1.0 / kTolFatigueDeficit)));
        x = select(m, xn, x);
        tq = select(m, tqn, tq);
        // A NaN error never passes (the comparison below is false), so such a
        // lane goes on to the cap; it is kept once seen, not overwritten by a
        // later substep's finite error.
        max_error = xsimd::select(m, xsimd::select((error > max_error) | xsimd::isnan(error), error, max_error), max_error);
        evaluations = xsimd::select(m, evaluations + B(4.0), evaluations);
      }
      const M passed = max_error <= one;
      const M done = pending && (passed || (n >= cap));
      capped = capped || (done && !passed);  // accepted over tolerance: the runner stops the scenario
      accepted_x = select(done, x, accepted_x);
      accepted_tq = select(done, tq, accepted_tq);
      accepted_error = xsimd::select(done, max_error, accepted_error);
      pending = pending && !done;
      // A failed tick is redone with the substeps that would bring the
      // error to kTargetError (the estimate grows as h^4), at least one more;
      // a NaN error goes to the cap.
      const B grow = xsimd::ceil(n * xsimd::sqrt(xsimd::sqrt(max_error * B(1.0 / kTargetError))));
      const B retry = xsimd::min(cap, xsimd::select(max_error < B(1e300), xsimd::max(n + one, grow), cap));
      n = xsimd::select(pending, retry, n);
    }
    // The next tick starts from the substeps that bring this tick's error to
    // kTargetError, within [n/2, cap].
    const M active = at(s.active) != zero;
    const B wanted = xsimd::ceil(n * xsimd::sqrt(xsimd::sqrt(accepted_error * B(1.0 / kTargetError))));
    const B next = xsimd::max(xsimd::max(xsimd::ceil(n * B(0.5)), one), xsimd::min(cap, wanted));
    n = xsimd::select(active, next, n);
    store(s, 0, accepted_x, accepted_tq);
    n.store_aligned(s.substeps);
    evaluations.store_aligned(s.torque_evaluations);
    xsimd::select(capped, one, zero).store_aligned(s.capped);
  }
};

}  // namespace
}  // namespace kneectl::batch
