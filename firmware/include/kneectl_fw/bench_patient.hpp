// The test bench's simulated patient, when it is not the paper's (issue 24:
// config/tired_patient.yaml's tired, weaker patient). A test-only record
// that the host writes (params_blob_test --write-bench) and QEMU's loader
// puts at bench_patient_offset in the parameter sector, after the parameter
// block; hal_mps2_sim.cpp reads it in images built with
// KNEECTL_FW_BENCH_PATIENT. The plant travels in the C API's own structs, so
// the fields are kneectl_fields.hpp's lists and are not listed again:
//   params.observer    the patient's T_a, T_f, T_r, μ_min; substeps = RK4 steps per tick
//   options.model      the patient's shank, passive and muscle torque (eq 1-3)
// Both sides are little-endian with the layout kneectl_c.cpp asserts.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kneectl/closed_loop.hpp"
#include "kneectl/kneectl.h"
#include "kneectl/kneectl_fields.hpp"
#include "kneectl/params_blob.h"

namespace kneectl_fw {

inline constexpr std::uint32_t bench_patient_magic = 0x42424E4Bu;  // bytes 'K' 'N' 'B' 'B'
inline constexpr std::uint32_t bench_patient_offset = 2048;        // from the sector's start

struct BenchPatient {
  std::uint32_t magic;
  std::uint32_t duration_ticks;  // ticks 0 … N are run
  float initial_state[4];        // the PlantState vector: θ, ω, α, 1 − μ (state_index)
  kneectl_params params;
  kneectl_options options;
  std::uint32_t crc32;  // kneectl_crc32 of every byte before it
};

// What a record may ask of the bench: RK4 steps per tick and a run length
// the bench can do within a test's time (an hour at 100 Hz).
inline constexpr std::uint32_t bench_max_substeps = 100;
inline constexpr std::uint32_t bench_max_duration_ticks = 360000;

inline std::uint32_t bench_crc32(const BenchPatient& b) noexcept {
  return kneectl_crc32(0, &b, offsetof(BenchPatient, crc32));
}

// A record is used only whole and in range: its magic, its CRC, its
// substeps in [1, bench_max_substeps] and its length within
// bench_max_duration_ticks (anything else: the paper's patient).
inline bool bench_record_valid(const BenchPatient& b) noexcept {
  return b.magic == bench_patient_magic && b.crc32 == bench_crc32(b) && b.params.observer.substeps >= 1u &&
         b.params.observer.substeps <= bench_max_substeps && b.duration_ticks <= bench_max_duration_ticks;
}

// The plant a record describes.
inline kneectl::PlantParams<float> bench_plant(const BenchPatient& b) noexcept {
  kneectl::ControllerConfig<float> k{};
  kneectl::c_fields::from_c(b.params, k);
  kneectl::c_fields::from_c(b.options, k);
  kneectl::PlantParams<float> plant = k.model;
  plant.muscle.dynamics = k.observer;
  return plant;
}

// The initial state a record describes.
inline kneectl::PlantState<float> bench_initial_state(const BenchPatient& b) noexcept {
  kneectl::PlantState<float> x;
  x << b.initial_state[0], b.initial_state[1], b.initial_state[2], b.initial_state[3];
  return x;
}

}  // namespace kneectl_fw
