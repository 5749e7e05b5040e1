// hal.h on QEMU mps2-an386. Board parts are real: the CMSDK APB watchdog
// (interrupt on NMI, reset on the second expiry) and CMSDK timer 0 as the
// free-running cycle counter. The sensor and actuators are the simulated
// knee (ClosedLoopConfig<float>{}: the paper's plant, initial state and RK4):
//   - the actuator "registers" hold the last written torque and stimulation;
//     while disabled the plant receives 0 whatever they hold;
//   - each sensor read returns the published plant state x_k with its
//     sample counter and pends PendSV, the lowest-priority exception, which
//     then advances the plant over one period with what the actuators apply
//     once the tick has returned: x_{k+1} = RK4(x_k, u_k), exactly the step
//     of ClosedLoop::run (spec §6), so the run through the interrupt path
//     is the closed loop's run;
//   - the step is computed into the other half of a double buffer and
//     published with one store of the counter, so a tick that preempts an
//     unfinished step reads the previous sample with the previous counter
//     (the supervisor's repeated-sample check), never a torn state.
// Semihosting (fault reports on the console) only in test builds
// (KNEECTL_FW_SEMIHOSTING); product builds keep the last fault in RAM.
#include "hal_mps2_sim.hpp"

#include "kneectl/closed_loop.hpp"
#include "kneectl_fw/hal.h"
#if defined(KNEECTL_FW_BENCH_PATIENT)
#include "kneectl_fw/bench_patient.hpp"
#endif
#include "mps2_an386.hpp"

#if defined(KNEECTL_FW_SEMIHOSTING)
#include "kneectl_fw/paper_figures.hpp"
#include "semihosting.hpp"
#endif

namespace {

namespace hw = kneectl_fw::mps2;

// The "hardware": actuator registers and the output gate.
struct ActuatorRegisters {
  volatile bool enabled;
  volatile float torque_Nm;
  volatile float current_mA;
  volatile float level;
};
ActuatorRegisters g_act{};
// What was applied just before the last switch to the safe state (reports).
struct LastLive {
  float torque_Nm, current_mA, level;
};
LastLive g_before_safe{};

// The simulated knee.
const kneectl::ClosedLoopConfig<float> g_bench{};
#if defined(KNEECTL_FW_BENCH_PATIENT)
kneectl::KneePlant<float> g_plant(g_bench.plant);  // or the bench record's (configure())
std::uint32_t g_substeps = g_bench.substeps;
std::uint32_t g_run_ticks = static_cast<std::uint32_t>(g_bench.duration_ticks + 1u);
#else
const kneectl::KneePlant<float> g_plant(g_bench.plant);
const std::uint32_t g_substeps = g_bench.substeps;
#endif
kneectl::PlantState<float> g_state[2] = {g_bench.initial_state, g_bench.initial_state};
volatile std::uint32_t g_sequence = 0;  // published sample: g_state[g_sequence & 1]
std::uint32_t g_steps_due = 0;  // sensor reads not yet followed by a plant step (atomic: ldrex/strex)
float g_dt_s = 0.01f;
bool g_configured = false;
kneectl_fw::sim::Recorder g_recorder = nullptr;

// The last report, for a debugger or a product build's post-mortem.
struct FaultRecord {
  std::uint32_t source;
  std::uint32_t code;
  std::uint32_t count;
};
volatile FaultRecord g_fault{};

void wdog_write(std::uint32_t address, std::uint32_t value) noexcept {
  hw::reg(hw::wdog_lock) = hw::wdog_unlock_key;
  hw::reg(address) = value;
  hw::reg(hw::wdog_lock) = 0;
}

}  // namespace

namespace kneectl_fw::sim {

void configure(float rate_hz) noexcept {
  g_dt_s = 1.0f / rate_hz;  // as ClosedLoop::run: Scalar(1) / rate_hz
  g_configured = true;
}
#if defined(KNEECTL_FW_BENCH_PATIENT)
bool use_bench_patient(const unsigned char* sector) noexcept {
  kneectl_fw::BenchPatient b;
  __builtin_memcpy(&b, sector + kneectl_fw::bench_patient_offset, sizeof b);
  if (!kneectl_fw::bench_record_valid(b)) return false;
  g_plant = kneectl::KneePlant<float>(kneectl_fw::bench_plant(b));
  g_substeps = b.params.observer.substeps;
  g_run_ticks = b.duration_ticks + 1u;
  const kneectl::PlantState<float> x0 = kneectl_fw::bench_initial_state(b);
  g_state[0] = x0;
  g_state[1] = x0;
  return true;
}
std::uint32_t run_ticks() noexcept { return g_run_ticks; }
#endif
void set_recorder(Recorder recorder) noexcept { g_recorder = recorder; }
Actuators actuators() noexcept {
  return {g_act.enabled, g_act.enabled ? g_act.torque_Nm : 0.0f, g_act.enabled ? g_act.current_mA : 0.0f,
          g_act.enabled ? g_act.level : 0.0f};
}
std::uint32_t plant_steps() noexcept { return g_sequence; }

}  // namespace kneectl_fw::sim

extern "C" {

void kneectl_hal_init(void) {
  kneectl_hal_disable_outputs();
  hw::reg(hw::timer0_ctrl) = 0;
  hw::reg(hw::timer0_reload) = 0xFFFFFFFFu;
  hw::reg(hw::timer0_value) = 0xFFFFFFFFu;
  hw::reg(hw::timer0_ctrl) = 1u;
}

int kneectl_hal_read_angle(kneectl_hal_angle* sample) {
  const std::uint32_t seq = g_sequence;
  sample->theta_rad = g_state[seq & 1u][kneectl::state_index::theta];
  sample->sequence = seq;
  sample->emergency_stop = 0;
  if (g_configured) {
    __atomic_fetch_add(&g_steps_due, 1u, __ATOMIC_SEQ_CST);
    hw::reg(hw::scb_icsr) = hw::icsr_pendsvset;
  }
  return 0;
}

void kneectl_hal_write_torque(float torque_Nm) { g_act.torque_Nm = torque_Nm; }

void kneectl_hal_write_stimulation(float current_mA, float level) {
  g_act.current_mA = current_mA;
  g_act.level = level;
}

// The simulated stimulator on this board cannot fail.
uint32_t kneectl_hal_read_stimulator_status(void) { return 0; }

void kneectl_hal_enable_outputs(void) { g_act.enabled = true; }

void kneectl_hal_disable_outputs(void) {
  if (g_act.enabled) g_before_safe = {g_act.torque_Nm, g_act.current_mA, g_act.level};
  g_act.enabled = false;
  g_act.torque_Nm = 0.0f;
  g_act.current_mA = 0.0f;
  g_act.level = 0.0f;
}

void kneectl_hal_watchdog_start(uint32_t timeout_us) {
  if (timeout_us == 0) {
    wdog_write(hw::wdog_control, 0);
    wdog_write(hw::wdog_intclr, 1);
    return;
  }
  wdog_write(hw::wdog_load, timeout_us * (hw::system_clock_hz / 1'000'000u));
  wdog_write(hw::wdog_control, hw::wdog_control_inten | hw::wdog_control_resen);
}

void kneectl_hal_kick_watchdog(void) { wdog_write(hw::wdog_intclr, 1); }

int kneectl_hal_watchdog_fired(void) { return (hw::reg(hw::wdog_mis) & 1u) != 0 ? 1 : 0; }

void kneectl_hal_report_fault(uint32_t source, uint32_t code) {
  g_fault.source = source;
  g_fault.code = code;
  g_fault.count = g_fault.count + 1u;
#if defined(KNEECTL_FW_SEMIHOSTING)
  namespace sh = kneectl_fw::semihosting;
  const auto put = [](const char* s) noexcept { sh::write(s); };
  namespace text = kneectl_fw::text;
  const kneectl_fw::sim::Actuators a = kneectl_fw::sim::actuators();
  put("hal_fault source ");
  text::put_uint(put, source);
  put(" code ");
  text::put_uint(put, code);
  put(" sample ");
  text::put_uint(put, g_sequence);
  put("\nhal_actuators enabled ");
  text::put_uint(put, a.enabled ? 1u : 0u);
  text::put_line_fixed(put, " torque_Nm", a.torque_Nm, 6);
  text::put_line_fixed(put, "hal_actuators current_mA", a.current_mA, 6);
  text::put_line_fixed(put, "hal_actuators level", a.level, 6);
  text::put_line_fixed(put, "hal_before_safe torque_Nm", g_before_safe.torque_Nm, 6);
  text::put_line_fixed(put, "hal_before_safe current_mA", g_before_safe.current_mA, 6);
  text::put_line_fixed(put, "hal_before_safe level", g_before_safe.level, 6);
#endif
}

uint32_t kneectl_hal_cycles(void) { return ~hw::reg(hw::timer0_value); }
uint32_t kneectl_hal_cycles_hz(void) { return hw::system_clock_hz; }

// The plant's step between two ticks (see the file comment).
void PendSV_Handler(void) {
  // One step per sensor read: after an overrun two reads may precede one
  // PendSV (the late tick read the previous sample again); the plant then
  // catches up so it never loses time, with what the actuators hold now.
  while (__atomic_load_n(&g_steps_due, __ATOMIC_SEQ_CST) != 0u) {
    __atomic_fetch_sub(&g_steps_due, 1u, __ATOMIC_SEQ_CST);  // SysTick may add one meanwhile
    const std::uint32_t seq = g_sequence;
    const kneectl::PlantState<float>& x = g_state[seq & 1u];
    if (g_recorder != nullptr) g_recorder(seq, x);
    const kneectl::PlantInput<float> u{g_act.enabled ? g_act.torque_Nm : 0.0f, g_act.enabled ? g_act.level : 0.0f};
    kneectl::PlantState<float> next = x;
    const kneectl::Rk4Stepper<float> stepper{g_substeps};
    stepper.advance(g_plant, next, u, g_dt_s);
    g_state[(seq + 1u) & 1u] = next;
    g_sequence = seq + 1u;
  }
}

}  // extern "C"
