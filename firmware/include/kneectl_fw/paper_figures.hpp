// Spec §8 figures of one closed-loop run, accumulated tick by tick from
// ClosedLoop's TickRecord, and their text form. Shared by the firmware (float,
// on the target) and the host reference program (double), so both compute the
// figures with the same code. No heap, no I/O of its own, no printf: numbers
// are written as fixed-point decimals by hand, through a caller's put(const
// char*) function.
//
// Text format (one "key value..." per line, between the two marker lines):
//   kneectl-figures-begin
//   scalar float|double
//   run_status <0 completed | 1 non-finite state | 2 integrator failed>
//   ticks_recorded <n>
//   rms_error_deg <x>                 RMS of r − θ over every recorded tick
//   fatigue_min_after_30s <x>         plant μ over ticks with t ≥ 30 s
//   fatigue_max_after_30s <x>
//   fatigue_end <x>                   plant μ at the last tick
//   max_error_after_ramp_deg <x>      |r − θ| over ticks with t > ramp_s
//   switch <tick> <from mode> <to mode>   one line per mode change, in order
//   switches <count>
//   switches_dropped <count>          changes beyond the fixed capacity
//   kneectl-figures-end
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>

#include "kneectl/closed_loop.hpp"
#include "kneectl/params_blob.h"

namespace kneectl_fw {

struct ModeSwitch {
  std::uint64_t tick;
  std::uint8_t from;
  std::uint8_t to;
};

template <typename Scalar>
struct PaperFigures {
  static constexpr std::uint32_t max_switches = 64;

  // Ticks from which the fatigue band and the post-ramp error are taken.
  std::uint64_t band_start_tick = 0;
  std::uint64_t ramp_end_tick = 0;

  std::uint64_t samples = 0;
  Scalar sum_sq_error_deg2 = Scalar(0);
  Scalar max_error_after_ramp_deg = Scalar(0);
  Scalar fatigue_min_after_30s = Scalar(1);
  Scalar fatigue_max_after_30s = Scalar(0);
  Scalar fatigue_end = Scalar(0);
  std::uint8_t last_mode = 0;
  ModeSwitch switches[max_switches]{};
  std::uint32_t switch_count = 0;
  std::uint32_t switches_dropped = 0;
  std::uint8_t run_status = 0;

  // Band from t = 30 s; post-ramp from the first tick after the ramp.
  static PaperFigures for_config(const kneectl::ClosedLoopConfig<Scalar>& config) noexcept {
    PaperFigures f{};
    const Scalar rate = config.controller.rate_hz;
    // 32-bit conversions: see put_fixed.
    f.band_start_tick = static_cast<std::uint32_t>(std::ceil(Scalar(30) * rate));
    f.ramp_end_tick = static_cast<std::uint32_t>(std::floor(config.controller.reference.ramp_s * rate)) + 1u;
    return f;
  }

  void add(const kneectl::TickRecord<Scalar>& r) noexcept {
    const Scalar rad_to_deg = Scalar(180) / std::numbers::pi_v<Scalar>;
    const Scalar error_deg = r.command.error_rad * rad_to_deg;
    sum_sq_error_deg2 += error_deg * error_deg;
    if (r.tick >= ramp_end_tick && std::fabs(error_deg) > max_error_after_ramp_deg)
      max_error_after_ramp_deg = std::fabs(error_deg);
    const Scalar mu = kneectl::fatigue_of(r.state);
    if (r.tick >= band_start_tick) {
      if (mu < fatigue_min_after_30s) fatigue_min_after_30s = mu;
      if (mu > fatigue_max_after_30s) fatigue_max_after_30s = mu;
    }
    fatigue_end = mu;
    const auto mode = static_cast<std::uint8_t>(r.command.mode);
    if (samples > 0 && mode != last_mode) {
      if (switch_count < max_switches)
        switches[switch_count++] = ModeSwitch{r.tick, last_mode, mode};
      else
        ++switches_dropped;
    }
    last_mode = mode;
    ++samples;
  }

  void finish(const kneectl::RunResult& result) noexcept { run_status = static_cast<std::uint8_t>(result.status); }

  [[nodiscard]] Scalar rms_error_deg() const noexcept {
    return samples == 0 ? Scalar(0) : std::sqrt(sum_sq_error_deg2 / static_cast<Scalar>(samples));
  }
};

// A CRC-32 over every tick's bits (float runs): θ of x_k, then the
// command's torque, u, current, mode, status and fault. Two runs with the
// same digest agree bit for bit on all of them at every tick (up to CRC
// collisions). Printed as "trace_crc32 0x…" and "trace_ticks n".
struct TraceDigest {
  std::uint32_t crc = 0;
  std::uint64_t ticks = 0;
  void add(float theta_rad, float torque_Nm, float u_fes, float current_mA, std::uint32_t mode, std::uint32_t status,
           std::uint32_t fault) noexcept {
    const float f[4] = {theta_rad, torque_Nm, u_fes, current_mA};
    const std::uint32_t w[3] = {mode, status, fault};
    unsigned char bytes[sizeof f + sizeof w];
    std::memcpy(bytes, f, sizeof f);
    std::memcpy(bytes + sizeof f, w, sizeof w);
    crc = kneectl_crc32(crc, bytes, sizeof bytes);
    ++ticks;
  }
};

namespace text {

// Unsigned decimal.
template <typename Put>
void put_uint(Put&& put, std::uint64_t v) {
  char buf[24];
  char* p = buf + sizeof buf;
  *--p = '\0';
  do {
    *--p = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v != 0);
  put(p);
}

// v rounded to `decimals` places (≤ 9), e.g. 0.894712. The scaling happens in
// Scalar, so a float prints about 7 significant digits truthfully.
template <typename Put, typename Scalar>
void put_fixed(Put&& put, Scalar v, unsigned decimals) {
  if (!std::isfinite(v)) {
    put("nan");
    return;
  }
  if (v < Scalar(0)) {
    put("-");
    v = -v;
  }
  std::uint32_t scale = 1;
  for (unsigned i = 0; i < decimals; ++i) scale *= 10u;
  const Scalar scaled = std::round(v * static_cast<Scalar>(scale));
  // 32-bit on purpose: libgcc converts float to 64-bit integers through
  // double arithmetic, which the firmware is kept free of.
  if (!(scaled < Scalar(4.0e9f))) {
    put("overflow");
    return;
  }
  const auto n = static_cast<std::uint32_t>(scaled);
  put_uint(put, n / scale);
  if (decimals == 0) return;
  char frac[12];
  std::uint32_t f = n % scale;
  frac[decimals] = '\0';
  for (unsigned i = decimals; i > 0; --i) {
    frac[i - 1] = static_cast<char>('0' + f % 10u);
    f /= 10u;
  }
  put(".");
  put(frac);
}

template <typename Put>
void put_hex32(Put&& put, std::uint32_t v) {
  char buf[11] = {'0', 'x'};
  for (int i = 0; i < 8; ++i) buf[2 + i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 0xFu];
  buf[10] = '\0';
  put(buf);
}

template <typename Put>
void put_line_uint(Put&& put, const char* key, std::uint64_t v) {
  put(key);
  put(" ");
  put_uint(put, v);
  put("\n");
}

template <typename Put, typename Scalar>
void put_line_fixed(Put&& put, const char* key, Scalar v, unsigned decimals) {
  put(key);
  put(" ");
  put_fixed(put, v, decimals);
  put("\n");
}

template <typename Put>
void put_trace(Put&& put, const TraceDigest& d) {
  put("trace_crc32 ");
  put_hex32(put, d.crc);
  put("\n");
  put_line_uint(put, "trace_ticks", d.ticks);
}

}  // namespace text

template <typename Scalar, typename Put>
void write_figures(const PaperFigures<Scalar>& f, Put&& put) {
  put("kneectl-figures-begin\n");
  put(sizeof(Scalar) == sizeof(float) ? "scalar float\n" : "scalar double\n");
  text::put_line_uint(put, "run_status", f.run_status);
  text::put_line_uint(put, "ticks_recorded", f.samples);
  text::put_line_fixed(put, "rms_error_deg", f.rms_error_deg(), 6);
  text::put_line_fixed(put, "fatigue_min_after_30s", f.fatigue_min_after_30s, 7);
  text::put_line_fixed(put, "fatigue_max_after_30s", f.fatigue_max_after_30s, 7);
  text::put_line_fixed(put, "fatigue_end", f.fatigue_end, 7);
  text::put_line_fixed(put, "max_error_after_ramp_deg", f.max_error_after_ramp_deg, 5);
  for (std::uint32_t i = 0; i < f.switch_count; ++i) {
    put("switch ");
    text::put_uint(put, f.switches[i].tick);
    put(" ");
    text::put_uint(put, f.switches[i].from);
    put(" ");
    text::put_uint(put, f.switches[i].to);
    put("\n");
  }
  text::put_line_uint(put, "switches", f.switch_count);
  text::put_line_uint(put, "switches_dropped", f.switches_dropped);
  put("kneectl-figures-end\n");
}

}  // namespace kneectl_fw
