// Runs the closed loop through any stepper and keeps, per tick, what the
// cross-checks compare: θ, μ and the mode.
#pragma once

#include <cstdint>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace kneectl_test {

struct Trajectory {
  std::vector<double> theta_rad;
  std::vector<double> fatigue;
  std::vector<kneectl::Mode> modes;
  kneectl::RunResult result{};
};

template <typename Stepper>
Trajectory record_run(const kneectl::ClosedLoopConfig<double>& cfg, Stepper& stepper) {
  kneectl::ClosedLoop<double> loop(cfg);
  Trajectory out;
  const auto n = static_cast<std::size_t>(cfg.duration_ticks + 1);
  out.theta_rad.reserve(n);
  out.fatigue.reserve(n);
  out.modes.reserve(n);
  out.result = loop.run(stepper, [&out](const kneectl::TickRecord<double>& r) {
    out.theta_rad.push_back(r.state[kneectl::state_index::theta]);
    out.fatigue.push_back(kneectl::fatigue_of(r.state));
    out.modes.push_back(r.command.mode);
  });
  return out;
}

}  // namespace kneectl_test
