// CvodeStepper: the reference integrator of spec §6. Integrates the knee
// plant between two ticks with the commands held, using SUNDIALS CVODE (BDF,
// Newton iteration, dense direct linear solver, the plant's analytic
// Jacobian). CVODE is re-initialised at every tick because the inputs jump
// there, and stops exactly at the tick (CVodeSetStopTime), so no interpolation
// past an input discontinuity ever happens.
//
// Configure, then tick: construction creates every SUNDIALS object and throws
// CvodeError on failure; advance() is noexcept, performs no heap allocation
// and no I/O (CVODE's own error printing is redirected into a fixed buffer;
// verified with SUNDIALS 6.4; the SUNDIALS 7 branch has not been compiled here),
// and reports failure by returning false. Its time per call is bounded by
// max_steps internal steps. double only (SUNDIALS is built for double).
// Not thread-safe; one stepper per simulation.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "kneectl/plant.hpp"

namespace kneectl {

// Thrown by the CvodeStepper constructor (configuration time) only.
class CvodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Solver work accumulated over all advance() calls (CVODE resets its own
// counters at every re-init; these do not reset until reset()).
struct CvodeStats {
  std::int64_t steps = 0;                   // internal BDF steps
  std::int64_t rhs_evals = 0;               // plant.derivative() calls
  std::int64_t jac_evals = 0;               // plant.jacobian() calls
  std::int64_t linear_setups = 0;           // Newton-matrix factorisations
  std::int64_t error_test_failures = 0;     // rejected steps (local error too large)
  std::int64_t nonlinear_iterations = 0;    // Newton iterations
  std::int64_t nonlinear_conv_failures = 0; // Newton convergence failures
  std::int64_t reinits = 0;                 // CVodeReInit calls = ticks advanced (or attempted)
};

struct CvodeTolerances {
  static constexpr double default_rtol = 1e-10;  // spec §7 simulation.cvode.rtol
  static constexpr double default_atol = 1e-12;  // spec §7 simulation.cvode.atol
};

class CvodeStepper {
 public:
  // rtol, atol: CVODE's scalar relative / absolute tolerances, finite and
  // >= 0 (CVODE itself decides at run time whether they are achievable).
  // max_steps: CVODE's mxstep, the internal-step budget of one tick
  // (>= 1; unset = CVODE's default of 500).
  // Throws CvodeError when a tolerance or max_steps is out of range or a
  // SUNDIALS object cannot be created.
  explicit CvodeStepper(double rtol = CvodeTolerances::default_rtol,
                        double atol = CvodeTolerances::default_atol,
                        std::optional<long> max_steps = std::nullopt);
  ~CvodeStepper();
  CvodeStepper(CvodeStepper&&) noexcept;
  CvodeStepper& operator=(CvodeStepper&&) noexcept;
  CvodeStepper(const CvodeStepper&) = delete;
  CvodeStepper& operator=(const CvodeStepper&) = delete;

  // Advances x over dt_s with u held (the Stepper concept of ClosedLoop::run).
  // Returns false, leaving x unchanged, when CVODE fails (the reason is in
  // error_message()) or when the stepper has already failed, dt_s <= 0 or x
  // is not finite. Real-time safe: noexcept, no allocation, no I/O.
  bool advance(const KneePlant<double>& plant, PlantState<double>& x, const PlantInput<double>& u,
               double dt_s) noexcept;

  // Sets the simulation clock back to 0 and clears the statistics and a
  // previous failure, so the stepper can run another simulation.
  void reset() noexcept;

  [[nodiscard]] const CvodeStats& stats() const noexcept;
  [[nodiscard]] bool failed() const noexcept;
  // Simulation time reached so far, s (sum of the dt_s advanced).
  [[nodiscard]] double time_s() const noexcept;
  // One line, empty unless failed(): CVODE's flag name, the time reached and
  // CVODE's own explanation. Not real-time safe (allocates).
  [[nodiscard]] std::string error_message() const;

  [[nodiscard]] double rtol() const noexcept;
  [[nodiscard]] double atol() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneectl
