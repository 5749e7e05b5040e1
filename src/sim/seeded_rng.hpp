// The one seeded generator of the simulation tools (fault injection's sensor
// noise, the sweep's draws, the property tests' random configurations): splitmix64, whose stream is the same on every
// compiler and standard library (std::normal_distribution's is not), and the
// uniform draws built on it. Deterministic, noexcept, no allocation.
#pragma once

#include <cstdint>

namespace kneectl::rng {

// One step: advances `state` and returns the next 64 random bits.
[[nodiscard]] inline std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  state += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// In [0, 1): 53 random bits (the tests' draws of gains and offsets).
[[nodiscard]] inline double uniform01(std::uint64_t& state) noexcept {
  return static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53;
}

// In (0, 1): 53 random bits centred in their interval, never 0, never 1.
[[nodiscard]] inline double uniform_open(std::uint64_t& state) noexcept {
  return (static_cast<double>(splitmix64(state) >> 11) + 0.5) * 0x1.0p-53;
}

// In (0, 1]: 53 random bits, never 0 (for log()).
[[nodiscard]] inline double uniform_open0(std::uint64_t& state) noexcept {
  return (static_cast<double>(splitmix64(state) >> 11) + 1.0) * 0x1.0p-53;
}

}  // namespace kneectl::rng
