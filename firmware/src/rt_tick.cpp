// The SysTick tick of rt_tick.hpp. Order inside one tick:
//   1. timestamp; releases missed since the previous tick (an overrun long
//      enough to swallow a SysTick) become kneectl_sample.missed_ticks;
//   2. the HAL's angle and sample counter (a sensor error becomes NaN: the
//      supervisor latches measurement_not_finite);
//   3. kneectl_tick_sample(): controller and safety supervisor;
//   4. the supervised torque and stimulation to the HAL, nothing else ever
//      reaches the actuators; a latched fault is reported once;
//   5. the watchdog is kicked only here, at the end of a completed tick;
//   6. accounting: overrun = the next release is already pending.
// Test builds can hang (KNEECTL_FW_HANG_AT_TICK), stall for 1.5 periods
// (KNEECTL_FW_STALL_AT_TICK) or fault (KNEECTL_FW_FAULT_AT_TICK) a tick on
// purpose, after step 4, so that live outputs are on when the watchdog or
// the fault handler takes over.
#include "rt_tick.hpp"

#include <cmath>
#include <limits>

#include "kneectl_fw/hal.h"
#include "mps2_an386.hpp"

#if defined(KNEECTL_FW_MEASURE_SUPERVISOR)
#include "supervisor_probe.hpp"
#endif

namespace kneectl_fw::rt {
namespace {

namespace hw = kneectl_fw::mps2;

kneectl_controller g_controller;
kneectl_command g_command;
Stats g_stats;
std::uint32_t g_last_release = 0;
std::uint32_t g_run_ticks = 0;
std::uint32_t g_reported_fault = KNEECTL_FAULT_NONE;
volatile bool g_done = false;

void stop_ticking() noexcept {
  hw::reg(hw::syst_csr) = 0;
  hw::reg(hw::scb_icsr) = hw::icsr_pendstclr;
  kneectl_hal_disable_outputs();
  kneectl_hal_watchdog_start(0);
  g_done = true;
}

}  // namespace

kneectl_error start(const kneectl_params& params, const kneectl_options& options, std::uint32_t run_ticks) noexcept {
  kneectl_hal_disable_outputs();
  const kneectl_error e = kneectl_init_with_options(&g_controller, &params, &options);
  if (e != KNEECTL_OK) return e;
  // One SysTick period per tick, a whole number of counter clocks in 24 bits.
  const float period = static_cast<float>(kneectl_hal_cycles_hz()) / params.rate_hz;
  if (!(period >= 1000.0f && period <= static_cast<float>(hw::syst_max_reload) + 1.0f) ||
      period != std::floor(period)) {
    g_controller.initialized = 0;
    return KNEECTL_ERROR_INVALID_PARAMS;
  }
  g_stats = Stats{};
  g_stats.period = static_cast<std::uint32_t>(period);
  const std::uint32_t a = kneectl_hal_cycles();
  const std::uint32_t b = kneectl_hal_cycles();
  g_stats.calibration = b - a;
  g_run_ticks = run_ticks;
  g_done = false;
  g_reported_fault = KNEECTL_FAULT_NONE;

  // SysTick above PendSV (the simulated plant's step, hal_mps2_sim.cpp).
  hw::reg(hw::scb_shpr3) = (0x40u << 24) | (0xE0u << 16);
  kneectl_hal_enable_outputs();
  const std::uint32_t period_us = 1'000'000u / static_cast<std::uint32_t>(params.rate_hz);
  // Three periods: a tick may run late by up to about two periods before the
  // board resets (the time since the last kick is one period plus the tick).
  kneectl_hal_watchdog_start(3u * period_us);
  hw::reg(hw::syst_rvr) = g_stats.period - 1u;
  hw::reg(hw::syst_cvr) = 0;
  hw::reg(hw::syst_csr) = hw::syst_csr_enable | hw::syst_csr_tickint | hw::syst_csr_clksource_cpu;
  return KNEECTL_OK;
}

bool done() noexcept { return g_done; }
const Stats& stats() noexcept { return g_stats; }
const kneectl_command& last_command() noexcept { return g_command; }

}  // namespace kneectl_fw::rt

using namespace kneectl_fw::rt;

extern "C" void SysTick_Handler() {
  const std::uint32_t entry = kneectl_hal_cycles();
  // SysTick counts down from period − 1 since the release this entry serves
  // (the latest one; a late entry serves it, not the one that pended).
  const std::uint32_t since_release = (g_stats.period - 1u) - kneectl_fw::mps2::reg(kneectl_fw::mps2::syst_cvr);
  Stats& s = g_stats;
  const std::uint32_t tick = s.ticks;

  // 1. releases missed: whole periods between this release and the last one
  // served, less one (consecutive differences: the 32-bit counter may wrap).
  const std::uint32_t release = entry - since_release;
  std::uint32_t missed = 0;
  if (tick > 0) {
    const std::uint32_t periods = (release - g_last_release + s.period / 2u) / s.period;
    if (periods > 1u) missed = periods - 1u;
  }
  g_last_release = release;

  // 2. the sample
  kneectl_hal_angle angle{};
  const int sensor_error = kneectl_hal_read_angle(&angle);
  kneectl_sample sample{};
  sample.theta_rad = sensor_error != 0 ? std::numeric_limits<float>::quiet_NaN() : angle.theta_rad;
  sample.sequence = angle.sequence;
  sample.has_sequence = 1u;
  sample.missed_ticks = missed;
  sample.emergency_stop = angle.emergency_stop;

  // The stimulator's own report (issue 22): latched by the controller, which
  // gives 0 mA from this tick and hands the knee to the motor.
  if (const std::uint32_t stim = kneectl_hal_read_stimulator_status(); stim != 0u)
    static_cast<void>(kneectl_report_stimulator_fault(&g_controller, stim));

  // 3. controller + supervisor
  const std::uint32_t c0 = kneectl_hal_cycles();
  const kneectl_error rc = kneectl_tick_sample(&g_controller, &sample, &g_command);
  const std::uint32_t c1 = kneectl_hal_cycles();

  // 4. outputs: only the supervised command, or the safe state
  if (rc != KNEECTL_OK) {
    kneectl_hal_disable_outputs();
    if (g_reported_fault == KNEECTL_FAULT_NONE) {
      g_reported_fault = 0xFFu;
      ++s.faults_reported;
      kneectl_hal_report_fault(KNEECTL_FW_FAULT_API, static_cast<std::uint32_t>(rc));
    }
  } else {
    kneectl_hal_write_torque(g_command.motor_torque_Nm);
    kneectl_hal_write_stimulation(g_command.current_mA, g_command.u_fes);
    if (g_command.fault != KNEECTL_FAULT_NONE && g_reported_fault == KNEECTL_FAULT_NONE) {
      g_reported_fault = g_command.fault;
      ++s.faults_reported;
      kneectl_hal_report_fault(KNEECTL_FW_FAULT_CONTROLLER, g_command.fault);
    }
  }

#if defined(KNEECTL_FW_MEASURE_SUPERVISOR)
  const std::uint32_t p0 = kneectl_hal_cycles();
  kneectl_fw::supervisor_probe(sample, g_command);
  const std::uint32_t p1 = kneectl_hal_cycles();
  s.supervisor.add(p1 - p0 - s.calibration, tick);
#endif
#if defined(KNEECTL_FW_HANG_AT_TICK)
  if (tick == KNEECTL_FW_HANG_AT_TICK) {
    for (;;) asm volatile("" ::: "memory");  // a tick that never ends: only the watchdog gets out
  }
#endif
#if defined(KNEECTL_FW_STALL_AT_TICK)
  if (tick == KNEECTL_FW_STALL_AT_TICK) {  // 1.5 periods: an overrun, within the watchdog's 3 periods
    while (kneectl_hal_cycles() - entry < s.period + s.period / 2u) asm volatile("" ::: "memory");
  }
#endif
#if defined(KNEECTL_FW_FAULT_AT_TICK)
  if (tick == KNEECTL_FW_FAULT_AT_TICK) asm volatile("udf #0");  // UsageFault, escalated to HardFault
#endif

  // 5. alive: the tick completed
  kneectl_hal_kick_watchdog();

  // 6. accounting
  s.missed_ticks += missed;
  if ((kneectl_fw::mps2::reg(kneectl_fw::mps2::scb_icsr) & kneectl_fw::mps2::icsr_pendstset) != 0) ++s.overruns;
  s.controller.add(c1 - c0 - s.calibration, tick);
  s.ticks = tick + 1u;
  s.isr.add(kneectl_hal_cycles() - entry - s.calibration, tick);
  // Test builds: the end of a bounded run (not part of any tick's cost).
  if (g_run_ticks != 0 && s.ticks >= g_run_ticks) stop_ticking();
}
