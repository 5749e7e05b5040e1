// A short CVODE run for valgrind memcheck: 2 s of the paper scenario, a
// forced failure with its message, construction that throws half-way, and a
// move. Exit 0 only if every step behaved as expected; valgrind adds its own
// verdict (--error-exitcode) on leaks and invalid accesses.
#include <cstdio>
#include <string>
#include <utility>

#include "sim/cvode_stepper.hpp"
#include "kneectl/closed_loop.hpp"

int main() {
  int failures = 0;
  const auto check = [&failures](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "cvode_smoke: %s\n", what);
      ++failures;
    }
  };

  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.duration_ticks = 200;
  {
    kneectl::ClosedLoop<double> loop(cfg);
    kneectl::CvodeStepper stepper;
    const auto r = loop.run(stepper, [](const kneectl::TickRecord<double>&) {});
    check(r.status == kneectl::RunStatus::completed, "short paper run did not complete");
    check(stepper.stats().reinits == 200, "expected 200 re-inits");
    kneectl::CvodeStepper moved(std::move(stepper));
    check(moved.stats().reinits == 200, "statistics lost in a move");
  }
  {
    kneectl::ClosedLoop<double> loop(cfg);
    kneectl::CvodeStepper stepper(1e-30, 1e-30);
    const auto r = loop.run(stepper, [](const kneectl::TickRecord<double>&) {});
    check(r.status == kneectl::RunStatus::integrator_failed, "absurd tolerance did not fail");
    const std::string msg = stepper.error_message();  // frees CVodeGetReturnFlagName's string
    check(msg.find("CV_TOO_MUCH_ACC") != std::string::npos, "message lacks the flag name");
  }
  try {
    kneectl::CvodeStepper bad(1e-10, 1e-12, 0L);
    check(false, "max_steps 0 accepted");
  } catch (const kneectl::CvodeError&) {
  }
  return failures == 0 ? 0 : 1;
}
