// The firmware as firmware (docs/firmware.md): main sets up and idles; the
// SysTick tick (rt_tick.cpp) runs the controller behind the HAL (hal.h); on
// this board the HAL's hardware is the simulated knee (hal_mps2_sim.cpp).
//
// Parameters: the patient parameter block (params_blob.h: kneectl_params and
// kneectl_options) from the reserved flash sector at __params_start
// (mps2_an386.ld; QEMU's generic loader puts the file there), or, with
// KNEECTL_FW_DEFAULT_PARAMS, kneectl_default_params() and kneectl_default_options().
// A block the reader refuses, or params kneectl_init() refuses, leave the
// outputs disabled: no tick runs, the fault is reported (source
// KNEECTL_FW_FAULT_PARAMS, code 100 + kneectl_blob_error or 200 + the
// rt::start() error). So does a fault latched before the last reset
// (code 300 + its source; startup.cpp).
//
// Test builds (KNEECTL_FW_SEMIHOSTING) run the paper scenario's ticks
// (ClosedLoopConfig<float>{}: 10,001) and print the figures of
// paper_figures.hpp, the trace digest and the deadline accounting; exit status
// 0 when every tick ran once on its own plant sample, 3 otherwise, 5 when the
// parameters were refused. Product builds tick forever.
#include <bit>
#include <cstdint>

#include "hal_mps2_sim.hpp"
#include "kneectl/closed_loop.hpp"
#include "kneectl/kneectl.h"
#include "kneectl/params_blob.h"
#include "kneectl_fw/hal.h"
#include "rt_tick.hpp"

#if defined(KNEECTL_FW_SEMIHOSTING)
#include "kneectl_fw/paper_figures.hpp"
#include "semihosting.hpp"
#endif
#if defined(KNEECTL_FW_MEASURE_SUPERVISOR)
#include "supervisor_probe.hpp"
#endif

extern "C" {
extern const unsigned char __params_start[];
extern const unsigned char __params_end[];
extern volatile std::uint32_t kneectl_fw_fault_latch[2];  // startup.cpp
}

namespace {

using kneectl_fw::rt::Stats;

#if defined(KNEECTL_FW_SEMIHOSTING)
namespace sh = kneectl_fw::semihosting;
namespace text = kneectl_fw::text;
const auto put = [](const char* s) noexcept { sh::write(s); };

kneectl_fw::PaperFigures<float> g_figures{};
kneectl_fw::TraceDigest g_trace{};
std::uint32_t g_records = 0;
std::uint32_t g_record_mismatches = 0;  // plant sample ≠ tick: a tick read a stale or skipped sample

// Called by the simulated plant before each step, with x_k; the tick that
// read x_k has completed, so last_command() is tick k's.
#if defined(KNEECTL_FW_BENCH_PATIENT)
// The bench images' samples for the host float comparison
// (params_blob_test --compare-run): every 10th tick and every mode change.
struct BenchSample {
  std::uint32_t tick, mode;
  float theta_rad, fatigue_estimate;
};
constexpr std::uint32_t bench_max_samples = 4096;
BenchSample g_bench_samples[bench_max_samples];
std::uint32_t g_bench_count = 0;
std::uint32_t g_bench_last_mode = 0;
#endif

void record(std::uint32_t sequence, const kneectl::PlantState<float>& x) noexcept {
  const kneectl_command& c = kneectl_fw::rt::last_command();
  if (c.tick != sequence) ++g_record_mismatches;
#if defined(KNEECTL_FW_BENCH_PATIENT)
  if ((c.tick % 10u == 0u || c.mode != g_bench_last_mode) && g_bench_count < bench_max_samples)
    g_bench_samples[g_bench_count++] = {static_cast<std::uint32_t>(c.tick), c.mode,
                                        x[kneectl::state_index::theta], c.fatigue_estimate};
  g_bench_last_mode = c.mode;
#endif
  kneectl::TickRecord<float> r{};
  r.tick = c.tick;
  r.state = x;
  r.command.error_rad = c.error_rad;
  r.command.mode = static_cast<kneectl::Mode>(c.mode);
  g_figures.add(r);
  g_trace.add(x[kneectl::state_index::theta], c.motor_torque_Nm, c.u_fes, c.current_mA, c.mode, c.status, c.fault);
  ++g_records;
}

void put_duration(const char* name, const kneectl_fw::rt::Duration& d, std::uint32_t ticks) {
  put("rt_");
  put(name);
  text::put_line_uint(put, "_max_counts", d.max);
  put("rt_");
  put(name);
  text::put_line_uint(put, "_max_tick", d.max_tick);
  put("rt_");
  put(name);
  text::put_line_uint(put, "_sum_counts", d.sum);
  put("rt_");
  put(name);
  // µs at the 25 MHz counter clock: 25 counts per µs.
  text::put_line_fixed(put, "_max_us", static_cast<float>(d.max) / 25.0f, 3);
  put("rt_");
  put(name);
  text::put_line_fixed(put, "_mean_us",
                       ticks == 0 ? 0.0f : static_cast<float>(d.sum) / static_cast<float>(ticks) / 25.0f, 3);
}
#endif

// Waiting for the next interrupt. On a board: WFI. Test builds run under
// QEMU with -icount ...,sleep=off (virtual time jumps over idle periods, so
// 100 s of ticks take seconds); QEMU 7.2 then wakes a WFI on SysTick one
// period late (every other tick is lost: measured, docs/firmware.md), so
// there the idle loop spins on NOPs instead, which QEMU counts as time.
inline void idle() noexcept {
#if defined(KNEECTL_FW_SEMIHOSTING)
  asm volatile("nop");
#else
  asm volatile("wfi");
#endif
}

// Outputs stay off; the fault goes to the HAL.
int refuse(std::uint32_t code, const char* why, const char* detail) noexcept {
  kneectl_hal_disable_outputs();
  kneectl_hal_report_fault(KNEECTL_FW_FAULT_PARAMS, code);
#if defined(KNEECTL_FW_SEMIHOSTING)
  put(why);
  put(detail);
  put("\n");
  text::put_line_uint(put, "rt_ticks", kneectl_fw::rt::stats().ticks);
  return 5;
#else
  static_cast<void>(why);
  static_cast<void>(detail);
  for (;;) asm volatile("wfi");
#endif
}

}  // namespace

extern "C" int kneectl_fw_main() {
  kneectl_hal_init();  // outputs disabled
  // A fault handler ran before the last reset (the watchdog's, typically):
  // stay safe. Only a power cycle (RAM lost) clears the latch.
  if (kneectl_fw_fault_latch[0] == 0x544C5546u)  // "FULT", as startup.cpp writes it
    return refuse(300u + kneectl_fw_fault_latch[1], "not started: ", "a fault before the last reset");
  kneectl_params params;
  kneectl_options options;
#if defined(KNEECTL_FW_DEFAULT_PARAMS)
  kneectl_default_params(&params);
  kneectl_default_options(&options);
#if defined(KNEECTL_FW_ESTIMATOR_TICK)
  // Measurement image only (fw_rt_cost_estimator): μ̂ from the estimator, to
  // count its tick on the target (issue 15).
  options.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
#endif
#else
  const auto sector = static_cast<std::size_t>(__params_end - __params_start);
  const kneectl_blob_error be = kneectl_params_blob_read(__params_start, sector, &params, &options);
  if (be != KNEECTL_BLOB_OK) return refuse(100u + static_cast<std::uint32_t>(be), "params refused: ", kneectl_blob_error_name(be));
#endif

  [[maybe_unused]] const kneectl::ClosedLoopConfig<float> bench{};
#if defined(KNEECTL_FW_BENCH_PATIENT)
  const bool bench_patient = kneectl_fw::sim::use_bench_patient(__params_start);
  put(bench_patient ? "bench patient: the record's\n" : "bench patient: the paper's\n");
#endif
  kneectl_fw::sim::configure(params.rate_hz);
#if defined(KNEECTL_FW_SEMIHOSTING)
  kneectl::ClosedLoopConfig<float> figures_config = bench;
  figures_config.controller.rate_hz = params.rate_hz;
  figures_config.controller.reference.ramp_s = params.reference.ramp_s;
  g_figures = kneectl_fw::PaperFigures<float>::for_config(figures_config);
  kneectl_fw::sim::set_recorder(record);
#if defined(KNEECTL_FW_BENCH_PATIENT)
  const std::uint32_t run_ticks = kneectl_fw::sim::run_ticks();
#else
  const auto run_ticks = static_cast<std::uint32_t>(bench.duration_ticks + 1u);
#endif
#else
  const std::uint32_t run_ticks = 0;  // forever
#endif
#if defined(KNEECTL_FW_MEASURE_SUPERVISOR)
  kneectl_fw::supervisor_probe_init(params);
#endif
  const kneectl_error se = kneectl_fw::rt::start(params, options, run_ticks);
  if (se != KNEECTL_OK)
    return refuse(200u + static_cast<std::uint32_t>(se), "params refused: ", "kneectl_init_with_options or rate_hz");

  // Idle: everything happens in SysTick and PendSV.
  while (!kneectl_fw::rt::done()) idle();

#if defined(KNEECTL_FW_SEMIHOSTING)
  const Stats& s = kneectl_fw::rt::stats();
  kneectl::RunResult result{};
  result.ticks_recorded = g_records;
  g_figures.finish(result);
  kneectl_fw::write_figures(g_figures, put);
  text::put_trace(put, g_trace);
  text::put_line_uint(put, "sizeof_controller_bytes", sizeof(kneectl::HybridController<float>));
  text::put_line_uint(put, "rt_ticks", s.ticks);
  text::put_line_uint(put, "rt_overruns", s.overruns);
  text::put_line_uint(put, "rt_missed_ticks", s.missed_ticks);
  text::put_line_uint(put, "rt_period_counts", s.period);
  text::put_line_uint(put, "rt_calibration_counts", s.calibration);
  text::put_line_uint(put, "rt_faults_reported", s.faults_reported);
  put_duration("isr", s.isr, s.ticks);
  put_duration("ctrl", s.controller, s.ticks);
#if defined(KNEECTL_FW_MEASURE_SUPERVISOR)
  put_duration("sup", s.supervisor, s.ticks);
#endif
#if defined(KNEECTL_FW_BENCH_PATIENT)
  for (std::uint32_t i = 0; i < g_bench_count; ++i) {
    const BenchSample& b = g_bench_samples[i];
    put("bench_sample ");
    text::put_uint(put, b.tick);
    put(" ");
    text::put_uint(put, b.mode);
    put(" ");
    text::put_hex32(put, std::bit_cast<std::uint32_t>(b.theta_rad));  // exact bits
    put(" ");
    text::put_hex32(put, std::bit_cast<std::uint32_t>(b.fatigue_estimate));
    put("\n");
  }
  text::put_line_uint(put, "bench_samples", g_bench_count);
#endif
  text::put_line_uint(put, "rt_plant_steps", kneectl_fw::sim::plant_steps());
  text::put_line_uint(put, "rt_records", g_records);
  text::put_line_uint(put, "rt_record_mismatches", g_record_mismatches);
  const kneectl_fw::sim::Actuators a = kneectl_fw::sim::actuators();
  text::put_line_uint(put, "end_actuators_enabled", a.enabled ? 1u : 0u);
#if defined(KNEECTL_FW_STALL_AT_TICK)
  // One tick ran 1.5 periods: one overrun; the next release was served late,
  // not lost, so no missed tick, no fault, and every tick still ran once.
  // (That late tick read the previous sample again, so the recorder's
  // pairing of samples and ticks is off by one from there: not checked.)
  const bool ok = s.ticks == run_ticks && s.overruns == 1 && s.missed_ticks == 0 && s.faults_reported == 0 &&
                  !a.enabled;
#else
  const bool ok = s.ticks == run_ticks && g_records == run_ticks && g_record_mismatches == 0 && s.overruns == 0 &&
                  s.missed_ticks == 0 && !a.enabled;
#endif
  put(ok ? "rt run ok\n" : "rt run FAILED\n");
  return ok ? 0 : 3;
#else
  return 0;
#endif
}
