// The test bench side of hal_mps2_sim.cpp: what the simulated hardware
// applies, and a recorder called once per plant step (before it) with the
// state the sensor was read from.
#pragma once

#include <cstdint>

#include "kneectl/plant.hpp"

namespace kneectl_fw::sim {

struct Actuators {
  bool enabled;
  float torque_Nm;   // what the motor applies (0 while disabled)
  float current_mA;  // what the stimulator applies (0 while disabled)
  float level;       // u the muscle receives (0 while disabled)
};

// The plant advances 1/rate_hz per sensor read (ClosedLoopConfig<float>{}'s
// plant, initial state and RK4 substeps: the paper scenario).
void configure(float rate_hz) noexcept;

#if defined(KNEECTL_FW_BENCH_PATIENT)
// The patient of a bench record (kneectl_fw/bench_patient.hpp) in the
// parameter sector, instead of the paper's: its plant, initial state, RK4
// substeps and run length. False (the paper's kept) when there is none.
bool use_bench_patient(const unsigned char* sector) noexcept;
[[nodiscard]] std::uint32_t run_ticks() noexcept;  // ticks the bench runs
#endif

using Recorder = void (*)(std::uint32_t sequence, const kneectl::PlantState<float>& x);
void set_recorder(Recorder recorder) noexcept;

[[nodiscard]] Actuators actuators() noexcept;
[[nodiscard]] std::uint32_t plant_steps() noexcept;

}  // namespace kneectl_fw::sim
