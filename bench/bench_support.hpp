// Shared by the benchmarks and the callgrind driver: the paper scenario's
// configuration, its measured θ trajectory (so a controller benchmark sees the
// inputs it sees in the closed loop, both modes included) and a sink that
// keeps the loop's records observable without doing I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "kneectl/closed_loop.hpp"

namespace kneectl::bench {

inline constexpr std::uint64_t kPaperTicks = 10000;     // N: ticks 0 … N recorded (spec §6)
inline constexpr std::size_t kPaperRecords = kPaperTicks + 1;
inline constexpr std::uint32_t kPaperSubsteps = 10;

template <typename Scalar>
[[nodiscard]] ClosedLoopConfig<Scalar> paper_config(std::uint64_t duration_ticks = kPaperTicks,
                                                    std::uint32_t substeps = kPaperSubsteps) {
  ClosedLoopConfig<Scalar> c{};
  c.duration_ticks = duration_ticks;
  c.substeps = substeps;
  c.controller.observer_substeps = substeps;  // spec §4 step 6: same substeps as the plant
  return c;
}

// Folds every record into a few numbers: cheap, but the compiler cannot drop
// the records (the caller passes the result to DoNotOptimize).
template <typename Scalar>
struct FoldSink {
  Scalar theta_sum = Scalar(0);
  std::uint64_t mode_sum = 0;
  void operator()(const TickRecord<Scalar>& r) noexcept {
    theta_sum += r.state[state_index::theta] + r.command.u_fes + r.command.motor_torque_Nm + r.torques.fes_Nm;
    mode_sum += static_cast<std::uint64_t>(r.command.mode);
  }
};

// θ_k and the plant state x_k of every tick of the paper run (RK4, 10 substeps).
template <typename Scalar>
struct PaperTrajectory {
  std::array<Scalar, kPaperRecords> theta{};
  std::array<PlantState<Scalar>, kPaperRecords> state{};
  std::array<PlantInput<Scalar>, kPaperRecords> input{};
};

template <typename Scalar>
void record_paper_trajectory(PaperTrajectory<Scalar>& out) noexcept {
  ClosedLoop<Scalar> loop(paper_config<Scalar>());
  loop.run([&out](const TickRecord<Scalar>& r) noexcept {
    out.theta[r.tick] = r.state[state_index::theta];
    out.state[r.tick] = r.state;
    out.input[r.tick] = PlantInput<Scalar>{r.command.motor_torque_Nm, r.command.u_fes};
  });
}

}  // namespace kneectl::bench
