// Fixed work for callgrind instruction counts (scripts/bench.sh):
//   kneectl_instr WHAT COUNT
// runs COUNT units of WHAT after a fixed set-up (recording the paper run's
// trajectory, which the per-unit inputs come from). Counting COUNT and
// 2·COUNT units and taking (I(2·COUNT) − I(COUNT)) / COUNT cancels process
// start-up and set-up. It also counts heap allocations (a replaced global
// operator new) made during the measured units and prints them.
//   tick / tick_float   one HybridController::tick (double / float)
//   tick_protected[_float]  the same with every protection on (issue 10)
//   tick_estimator[_float]  the paper tick with the fatigue estimator (issue 15)
//   observer            one FatigueObserver::advance (10 RK4 substeps, 2 states)
//   rhs                 one KneePlant::derivative
//   rk4tick             one plant tick: RK4, 10 substeps
//   scenario            one paper scenario: 10,001 ticks, RK4 × 10, folding sink
// `kneectl_instr scenario COUNT DURATION_S SUBSTEPS` runs another duration
// (at 100 Hz) and RK4 substep count (plant and observer) instead.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

#include "bench_support.hpp"
#include "kneectl/core.hpp"

namespace {
std::uint64_t g_allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using kneectl::bench::kPaperRecords;
using kneectl::bench::kPaperTicks;

volatile double g_sink = 0.0;  // keeps every result observable

template <typename Scalar>
double run_ticks(const kneectl::bench::PaperTrajectory<Scalar>& traj, std::uint64_t count, bool estimator = false) {
  kneectl::ControllerConfig<Scalar> config = kneectl::bench::paper_config<Scalar>().controller;
  config.estimator.enabled = estimator;
  kneectl::HybridController<Scalar> controller(config);
  double acc = 0.0;
  std::size_t k = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    const kneectl::Command<Scalar> cmd = controller.tick(traj.theta[k]);
    acc += static_cast<double>(cmd.motor_torque_Nm + cmd.u_fes + cmd.fatigue_estimate);
    if (++k == kPaperRecords) {
      k = 0;
      controller.power_on_reset();
    }
  }
  return acc;
}

// One tick with every protection on, fed a full sample (bench_support.hpp).
template <typename Scalar>
double run_protected_ticks(const kneectl::bench::PaperTrajectory<Scalar>& traj, std::uint64_t count) {
  kneectl::HybridController<Scalar> controller(kneectl::bench::protected_controller<Scalar>());
  kneectl::SensorSample<Scalar> sample{};
  sample.has_sequence = true;
  double acc = 0.0;
  std::size_t k = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    sample.theta_rad = traj.theta[k];
    sample.sequence = static_cast<std::uint32_t>(k);
    const kneectl::Command<Scalar> cmd = controller.tick(sample);
    acc += static_cast<double>(cmd.motor_torque_Nm + cmd.u_fes + cmd.fatigue_estimate);
    if (++k == kPaperRecords) {
      k = 0;
      controller.power_on_reset();
    }
  }
  return acc;
}

int usage() {
  std::fputs("usage: kneectl_instr tick|tick_float|tick_protected|tick_protected_float|tick_estimator|"
             "tick_estimator_float|observer|rhs|rk4tick|scenario "
             "COUNT [DURATION_S SUBSTEPS]\n",
             stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) return usage();
  const char* what = argv[1];
  const std::uint64_t count = std::strtoull(argv[2], nullptr, 10);
  const std::uint64_t duration_ticks = argc == 5 ? std::strtoull(argv[3], nullptr, 10) * 100 : kPaperTicks;
  const auto substeps = static_cast<std::uint32_t>(argc == 5 ? std::strtoul(argv[4], nullptr, 10)
                                                             : kneectl::bench::kPaperSubsteps);
  if (substeps == 0 || duration_ticks == 0) return usage();

  // Fixed set-up, identical for every COUNT.
  auto traj = std::make_unique<kneectl::bench::PaperTrajectory<double>>();
  auto traj_f = std::make_unique<kneectl::bench::PaperTrajectory<float>>();
  kneectl::bench::record_paper_trajectory(*traj);
  kneectl::bench::record_paper_trajectory(*traj_f);
  const auto config = kneectl::bench::paper_config<double>();
  const kneectl::KneePlant<double> plant(config.plant);
  kneectl::ClosedLoop<double> loop(kneectl::bench::paper_config<double>(duration_ticks, substeps));

  const std::uint64_t allocations_before = g_allocations;
  double acc = 0.0;
  if (std::strcmp(what, "tick") == 0) {
    acc = run_ticks(*traj, count);
  } else if (std::strcmp(what, "tick_float") == 0) {
    acc = run_ticks(*traj_f, count);
  } else if (std::strcmp(what, "tick_estimator") == 0) {
    acc = run_ticks(*traj, count, true);
  } else if (std::strcmp(what, "tick_estimator_float") == 0) {
    acc = run_ticks(*traj_f, count, true);
  } else if (std::strcmp(what, "tick_protected") == 0) {
    acc = run_protected_ticks(*traj, count);
  } else if (std::strcmp(what, "tick_protected_float") == 0) {
    acc = run_protected_ticks(*traj_f, count);
  } else if (std::strcmp(what, "observer") == 0) {
    const kneectl::FatigueObserver<double> observer(config.controller.observer, 1.0 / config.controller.rate_hz,
                                                    config.controller.observer_substeps);
    kneectl::FatigueObserverState<double> s{};
    for (std::uint64_t i = 0; i < count; ++i) {
      observer.advance(s, traj->input[i % kPaperRecords].u_fes);
      acc += s.fatigue_deficit;
    }
  } else if (std::strcmp(what, "rhs") == 0) {
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::size_t k = i % kPaperRecords;
      acc += plant.derivative(traj->state[k], traj->input[k]).sum();
    }
  } else if (std::strcmp(what, "rk4tick") == 0) {
    const kneectl::Rk4Stepper<double> stepper{config.substeps};
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::size_t k = i % kPaperTicks;
      kneectl::PlantState<double> x = traj->state[k];
      stepper.advance(plant, x, traj->input[k], 0.01);
      acc += x.sum();
    }
  } else if (std::strcmp(what, "scenario") == 0) {
    for (std::uint64_t i = 0; i < count; ++i) {
      kneectl::bench::FoldSink<double> sink{};
      const kneectl::RunResult r = loop.run(sink);
      acc += sink.theta_sum + static_cast<double>(sink.mode_sum + r.ticks_recorded);
    }
  } else {
    return usage();
  }
  const std::uint64_t allocations = g_allocations - allocations_before;
  g_sink = acc;
  std::printf("%s %llu allocations %llu checksum %.17g\n", what, static_cast<unsigned long long>(count),
              static_cast<unsigned long long>(allocations), acc);
  return 0;
}
